//! The byte cursor of the MSH 4.1 parser: whitespace-delimited ASCII tokens and fixed-size
//! binary values in the file's encoding and byte order, with positions for error messages.

use super::Parse;

/// Binary byte order of a file; `None` in the reader means ASCII.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Endian {
    Little,
    Big,
}

/// A cursor over the file bytes reading MSH values in the file's encoding.
pub(super) struct Reader<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) pos: usize,
    pub(super) binary: Option<Endian>,
    pub(super) size_t: usize,
}

impl<'a> Reader<'a> {
    pub(super) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    pub(super) fn at_eof(&mut self) -> bool {
        self.skip_ws();
        self.pos >= self.bytes.len()
    }

    /// Position for error messages: the line in ASCII, the byte offset in binary.
    pub(super) fn here(&self) -> String {
        match self.binary {
            None => format!("line {}", 1 + self.bytes[..self.pos].iter().filter(|&&b| b == b'\n').count()),
            Some(_) => format!("byte {}", self.pos),
        }
    }

    pub(super) fn err<T>(&self, what: &str) -> Parse<T> {
        Err(format!("{what} (at {})", self.here()))
    }

    pub(super) fn skip_ws(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    /// The next whitespace-delimited ASCII token (also used for the ASCII parts of binary files).
    pub(super) fn token(&mut self, what: &str) -> Parse<&'a str> {
        self.skip_ws();
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return self.err(&format!("unexpected end of file, expected {what}"));
        }
        std::str::from_utf8(&self.bytes[start..self.pos])
            .or_else(|_| self.err(&format!("expected {what}, found non-text bytes")))
    }

    pub(super) fn ascii<T: std::str::FromStr>(&mut self, what: &str) -> Parse<T> {
        let tok = self.token(what)?;
        tok.parse().or_else(|_| self.err(&format!("expected {what}, found `{tok}`")))
    }

    /// Consumes the rest of the current line, including its newline.
    pub(super) fn end_line(&mut self) {
        while self.pos < self.bytes.len() {
            self.pos += 1;
            if self.bytes[self.pos - 1] == b'\n' {
                break;
            }
        }
    }

    pub(super) fn take<const N: usize>(&mut self, what: &str) -> Parse<[u8; N]> {
        if self.remaining() < N {
            return self.err(&format!("unexpected end of file, expected {what}"));
        }
        let mut b = [0u8; N];
        b.copy_from_slice(&self.bytes[self.pos..self.pos + N]);
        self.pos += N;
        Ok(b)
    }

    pub(super) fn size_t(&mut self, what: &str) -> Parse<u64> {
        match self.binary {
            None => self.ascii(what),
            Some(e) if self.size_t == 4 => {
                let b = self.take::<4>(what)?;
                Ok(u64::from(if e == Endian::Little { u32::from_le_bytes(b) } else { u32::from_be_bytes(b) }))
            }
            Some(e) => {
                let b = self.take::<8>(what)?;
                Ok(if e == Endian::Little { u64::from_le_bytes(b) } else { u64::from_be_bytes(b) })
            }
        }
    }

    pub(super) fn int(&mut self, what: &str) -> Parse<i32> {
        match self.binary {
            None => self.ascii(what),
            Some(e) => {
                let b = self.take::<4>(what)?;
                Ok(if e == Endian::Little { i32::from_le_bytes(b) } else { i32::from_be_bytes(b) })
            }
        }
    }

    pub(super) fn double(&mut self, what: &str) -> Parse<f64> {
        let v = match self.binary {
            None => self.ascii(what)?,
            Some(e) => {
                let b = self.take::<8>(what)?;
                if e == Endian::Little { f64::from_le_bytes(b) } else { f64::from_be_bytes(b) }
            }
        };
        if v.is_finite() { Ok(v) } else { self.err(&format!("non-finite {what}: {v}")) }
    }

    /// A count of items, each taking at least `min_bytes` bytes: bounded by the bytes left, so
    /// a corrupt count fails here instead of exhausting memory.
    pub(super) fn count(&mut self, what: &str, min_bytes: usize) -> Parse<usize> {
        let n = self.size_t(what)?;
        match usize::try_from(n) {
            Ok(n) if n.saturating_mul(min_bytes.max(1)) <= self.remaining() => Ok(n),
            _ => self.err(&format!("{what} = {n} exceeds what the rest of the file can hold")),
        }
    }

    /// Bytes of one item of `n` values in binary (lower bound 1 in ASCII).
    pub(super) fn item_bytes(&self, sizes: usize) -> usize {
        if self.binary.is_some() { sizes } else { 1 }
    }

    /// Expects `$End<name>` as the next token.
    pub(super) fn end_section(&mut self, name: &str) -> Parse<()> {
        let tag = format!("$End{name}");
        self.skip_ws();
        if self.bytes[self.pos..].starts_with(tag.as_bytes()) {
            self.pos += tag.len();
            Ok(())
        } else {
            self.err(&format!("expected `{tag}`"))
        }
    }
}
