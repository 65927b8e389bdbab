//! The sections of an MSH 4.1 file (`$MeshFormat`, `$PhysicalNames`, `$Entities`, `$Nodes`,
//! `$Elements`; other sections skipped), read into [`RawFile`]: the file's contents, still in
//! Gmsh tags.

use std::collections::{BTreeMap, HashMap};

use super::Parse;
use super::reader::{Endian, Reader};

/// One element block's worth of surface elements: the entity and the node tags.
pub(super) struct SurfaceElement {
    pub(super) entity: i32,
    pub(super) element_type: i32,
    pub(super) nodes: Vec<u64>,
}

/// The file's contents, still in Gmsh tags.
#[derive(Default)]
pub(super) struct RawFile {
    /// `(dimension, physical tag) → name`.
    pub(super) physical_names: BTreeMap<(i32, i32), String>,
    /// Surface entity tag → its physical group tags.
    pub(super) surface_groups: HashMap<i32, Vec<i32>>,
    /// Node tag → coordinates (µm).
    pub(super) nodes: HashMap<u64, [f64; 3]>,
    /// Tetrahedra: element tag and node tags.
    pub(super) tets: Vec<(u64, [u64; 4])>,
    /// Surface elements (triangles, quadrangles, higher order).
    pub(super) surface_elements: Vec<SurfaceElement>,
    seen_nodes: bool,
    seen_elements: bool,
}

/// Gmsh element types that may appear beside the tetrahedra: `(nodes per element, dimension)`.
fn element_shape(element_type: i32) -> Option<(usize, i32)> {
    Some(match element_type {
        15 => (1, 0),  // point
        1 => (2, 1),   // 2-node line
        8 => (3, 1),   // 3-node line
        26 => (4, 1),  // 4-node line
        2 => (3, 2),   // 3-node triangle
        3 => (4, 2),   // 4-node quadrangle
        9 => (6, 2),   // 6-node triangle
        10 => (9, 2),  // 9-node quadrangle
        16 => (8, 2),  // 8-node quadrangle
        20 => (9, 2),  // 9-node triangle (incomplete)
        21 => (10, 2), // 10-node triangle
        4 => (4, 3),   // 4-node tetrahedron
        _ => return None,
    })
}

/// Names of the 3D element types the importer rejects, for the error message.
fn volume_type_name(element_type: i32) -> &'static str {
    match element_type {
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        11 => "10-node tetrahedron",
        12 => "27-node hexahedron",
        13 => "18-node prism",
        14 => "14-node pyramid",
        17 => "20-node hexahedron",
        18 => "15-node prism",
        19 => "13-node pyramid",
        _ => "element",
    }
}

impl RawFile {
    pub(super) fn parse(bytes: &[u8]) -> Parse<Self> {
        let mut r = Reader { bytes, pos: 0, binary: None, size_t: 8 };
        let mut raw = RawFile::default();
        let mut first = true;
        while !r.at_eof() {
            let header = r.token("a section header")?;
            let Some(name) = header.strip_prefix('$') else {
                return r.err(&format!("expected a section header `$Name`, found `{header}`"));
            };
            if first && name != "MeshFormat" {
                return r.err("not an MSH file: it must start with `$MeshFormat`");
            }
            first = false;
            r.end_line();
            match name {
                "MeshFormat" => Self::mesh_format(&mut r)?,
                "PhysicalNames" => raw.physical_names(&mut r)?,
                "Entities" => raw.entities(&mut r)?,
                "Nodes" => raw.nodes(&mut r)?,
                "Elements" => raw.elements(&mut r)?,
                _ => {
                    // skip an unknown section to its end tag
                    let tag = format!("$End{name}");
                    let rest = &r.bytes[r.pos..];
                    match rest.windows(tag.len()).position(|w| w == tag.as_bytes()) {
                        Some(i) => r.pos += i,
                        None => return r.err(&format!("section `${name}` has no `{tag}`")),
                    }
                }
            }
            r.end_section(name)?;
        }
        if first {
            return Err("empty file".into());
        }
        if !raw.seen_nodes {
            return Err("no `$Nodes` section".into());
        }
        if !raw.seen_elements {
            return Err("no `$Elements` section".into());
        }
        Ok(raw)
    }

    fn mesh_format(r: &mut Reader) -> Parse<()> {
        let version = r.token("the MSH version")?;
        if version != "4.1" {
            return r.err(&format!(
                "MSH version {version} is not supported; export MSH 4.1 (gmsh -format msh41)"
            ));
        }
        let file_type: i32 = r.ascii("the file type (0 = ASCII, 1 = binary)")?;
        let data_size: usize = r.ascii("the data size")?;
        match file_type {
            0 => {}
            1 => {
                if data_size != 4 && data_size != 8 {
                    return r.err(&format!("unsupported binary data size {data_size} (expected 4 or 8)"));
                }
                r.size_t = data_size;
                r.end_line();
                let b = r.take::<4>("the binary endianness marker")?;
                r.binary = if i32::from_le_bytes(b) == 1 {
                    Some(Endian::Little)
                } else if i32::from_be_bytes(b) == 1 {
                    Some(Endian::Big)
                } else {
                    return r.err("invalid binary endianness marker (expected the integer 1)");
                };
            }
            _ => return r.err(&format!("invalid file type {file_type} (expected 0 or 1)")),
        }
        Ok(())
    }

    /// `$PhysicalNames` is ASCII in both encodings: `dim tag "name"` per group.
    fn physical_names(&mut self, r: &mut Reader) -> Parse<()> {
        let n: usize = r.ascii("the number of physical names")?;
        if n > r.remaining() {
            return r.err(&format!("{n} physical names exceed the file size"));
        }
        for _ in 0..n {
            let dim: i32 = r.ascii("a physical group dimension")?;
            let tag: i32 = r.ascii("a physical group tag")?;
            r.skip_ws();
            if r.bytes.get(r.pos) != Some(&b'"') {
                return r.err("expected a quoted physical name");
            }
            let start = r.pos + 1;
            let Some(len) = r.bytes[start..].iter().position(|&b| b == b'"' || b == b'\n') else {
                return r.err("unterminated physical name");
            };
            if r.bytes[start + len] != b'"' {
                return r.err("unterminated physical name");
            }
            let name = String::from_utf8_lossy(&r.bytes[start..start + len]).into_owned();
            r.pos = start + len + 1;
            self.physical_names.insert((dim, tag), name);
        }
        Ok(())
    }

    fn entities(&mut self, r: &mut Reader) -> Parse<()> {
        let mut counts = [0usize; 4];
        for (d, c) in counts.iter_mut().enumerate() {
            *c = r.count(&format!("the number of {d}-dimensional entities"), r.item_bytes(4))?;
        }
        for (dim, &count) in counts.iter().enumerate() {
            for _ in 0..count {
                let tag = r.int("an entity tag")?;
                let n_coords = if dim == 0 { 3 } else { 6 };
                for _ in 0..n_coords {
                    r.double("an entity coordinate")?;
                }
                let n_phys = r.count("the number of physical tags", r.item_bytes(4))?;
                let mut phys = Vec::with_capacity(n_phys);
                for _ in 0..n_phys {
                    phys.push(r.int("a physical tag")?);
                }
                if dim > 0 {
                    let n_bound = r.count("the number of bounding entities", r.item_bytes(4))?;
                    for _ in 0..n_bound {
                        r.int("a bounding entity tag")?;
                    }
                }
                if dim == 2 && !phys.is_empty() {
                    self.surface_groups.entry(tag).or_default().extend(phys);
                }
            }
        }
        Ok(())
    }

    fn nodes(&mut self, r: &mut Reader) -> Parse<()> {
        if self.seen_nodes {
            return r.err("a second `$Nodes` section");
        }
        self.seen_nodes = true;
        let sz = r.size_t;
        let n_blocks = r.count("the number of node blocks", r.item_bytes(12 + sz))?;
        let n_nodes = r.count("the number of nodes", r.item_bytes(sz + 24))?;
        r.size_t("the minimum node tag")?;
        r.size_t("the maximum node tag")?;
        self.nodes.reserve(n_nodes);
        let mut total = 0usize;
        for _ in 0..n_blocks {
            let dim = r.int("the entity dimension")?;
            r.int("the entity tag")?;
            let parametric = r.int("the parametric flag")?;
            if !(0..=3).contains(&dim) || !(0..=1).contains(&parametric) {
                return r.err(&format!("invalid node block: dimension {dim}, parametric flag {parametric}"));
            }
            let n_extra = if parametric == 1 { dim as usize } else { 0 };
            let n = r.count("the number of nodes in a block", r.item_bytes(sz + 8 * (3 + n_extra)))?;
            let mut tags = Vec::with_capacity(n);
            for _ in 0..n {
                tags.push(r.size_t("a node tag")?);
            }
            for tag in tags {
                let p = [r.double("x")?, r.double("y")?, r.double("z")?];
                for _ in 0..n_extra {
                    r.double("a parametric coordinate")?;
                }
                if self.nodes.insert(tag, p).is_some() {
                    return r.err(&format!("node tag {tag} defined twice"));
                }
            }
            total += n;
        }
        if total != n_nodes {
            return r.err(&format!("the node blocks hold {total} nodes, the header announces {n_nodes}"));
        }
        Ok(())
    }

    fn elements(&mut self, r: &mut Reader) -> Parse<()> {
        if self.seen_elements {
            return r.err("a second `$Elements` section");
        }
        self.seen_elements = true;
        let sz = r.size_t;
        let n_blocks = r.count("the number of element blocks", r.item_bytes(12 + sz))?;
        let n_elements = r.count("the number of elements", r.item_bytes(2 * sz))?;
        r.size_t("the minimum element tag")?;
        r.size_t("the maximum element tag")?;
        let mut total = 0usize;
        for _ in 0..n_blocks {
            let dim = r.int("the entity dimension")?;
            let entity = r.int("the entity tag")?;
            let element_type = r.int("the element type")?;
            let n_per = match element_shape(element_type) {
                Some((n_per, d)) if d == dim => n_per,
                Some((_, d)) => {
                    return r.err(&format!(
                        "element type {element_type} is {d}-dimensional but its block is on a {dim}-dimensional entity"
                    ));
                }
                None if dim == 3 => {
                    return r.err(&format!(
                        "unsupported element type {element_type} ({}) in volume entity {entity}: \
                         only 4-node tetrahedra (type 4) are supported",
                        volume_type_name(element_type)
                    ));
                }
                None => return r.err(&format!("unsupported element type {element_type}")),
            };
            let n = r.count("the number of elements in a block", r.item_bytes(sz * (1 + n_per)))?;
            for _ in 0..n {
                let tag = r.size_t("an element tag")?;
                let mut nodes = Vec::with_capacity(n_per);
                for _ in 0..n_per {
                    nodes.push(r.size_t("an element node tag")?);
                }
                match dim {
                    3 => self.tets.push((tag, [nodes[0], nodes[1], nodes[2], nodes[3]])),
                    2 => self.surface_elements.push(SurfaceElement { entity, element_type, nodes }),
                    _ => {}
                }
            }
            total += n;
        }
        if total != n_elements {
            return r.err(&format!(
                "the element blocks hold {total} elements, the header announces {n_elements}"
            ));
        }
        Ok(())
    }
}
