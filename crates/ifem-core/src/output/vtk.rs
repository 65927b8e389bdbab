//! VTK XML unstructured grids (`.vtu`) and ParaView collections (`.pvd`), written as ASCII.
//!
//! Values are written with Rust's shortest round-trip formatting, so reading a file back gives
//! the written `f64` values bit for bit (the read-back test relies on it). ASCII keeps the files
//! readable and dependency-free; at the paper's 88,200-node mesh a fluid frame is ~5 MB.
//!
//! ```
//! use ifem_core::output::vtk::{CellType, DataArray, UnstructuredGrid};
//! let mut g = UnstructuredGrid::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
//! g.add_cells(CellType::Triangle, &[0, 1, 2]).unwrap();
//! g.point_data.push(DataArray::f64("temperature", 1, vec![1.0, 2.0, 3.0]));
//! let xml = g.to_xml().unwrap();
//! assert!(xml.contains("NumberOfPoints=\"3\" NumberOfCells=\"1\""));
//! ```

use std::fmt::Write;

use crate::CoreError;

/// VTK cell types used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellType {
    /// VTK_TRIANGLE (5).
    Triangle,
    /// VTK_TETRA (10).
    Tetra,
    /// VTK_HEXAHEDRON (12).
    Hexahedron,
}

impl CellType {
    /// VTK type id.
    pub fn id(self) -> u8 {
        match self {
            CellType::Triangle => 5,
            CellType::Tetra => 10,
            CellType::Hexahedron => 12,
        }
    }

    /// Nodes per cell.
    pub fn n_nodes(self) -> usize {
        match self {
            CellType::Triangle => 3,
            CellType::Tetra => 4,
            CellType::Hexahedron => 8,
        }
    }
}

/// Values of a data array.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Float64.
    F64(Vec<f64>),
    /// Int32.
    I32(Vec<i32>),
}

/// A named point or cell data array with `components` values per entry.
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    /// Name shown in ParaView.
    pub name: String,
    /// Components per entry (1 scalar, 3 vector).
    pub components: usize,
    /// The values, entry after entry.
    pub values: Values,
}

impl DataArray {
    /// A Float64 array.
    pub fn f64(name: &str, components: usize, values: Vec<f64>) -> Self {
        Self { name: name.into(), components, values: Values::F64(values) }
    }

    /// An Int32 array.
    pub fn i32(name: &str, components: usize, values: Vec<i32>) -> Self {
        Self { name: name.into(), components, values: Values::I32(values) }
    }

    /// A Float64 vector array from 3-vectors.
    pub fn vectors(name: &str, v: &[[f64; 3]]) -> Self {
        Self::f64(name, 3, v.iter().flatten().copied().collect())
    }

    fn len(&self) -> usize {
        match &self.values {
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
        }
    }
}

/// An unstructured grid: points, cells, point data and cell data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnstructuredGrid {
    /// Point coordinates.
    pub points: Vec<[f64; 3]>,
    /// Cell connectivity, flattened.
    pub connectivity: Vec<usize>,
    /// End offset of every cell in `connectivity`.
    pub offsets: Vec<usize>,
    /// VTK type of every cell.
    pub types: Vec<u8>,
    /// Arrays with one entry per point.
    pub point_data: Vec<DataArray>,
    /// Arrays with one entry per cell.
    pub cell_data: Vec<DataArray>,
}

impl UnstructuredGrid {
    /// A grid of `points` and no cells yet.
    pub fn new(points: Vec<[f64; 3]>) -> Self {
        Self { points, ..Default::default() }
    }

    /// Adds cells of one type from flattened connectivity.
    pub fn add_cells(&mut self, kind: CellType, connectivity: &[usize]) -> Result<(), CoreError> {
        let k = kind.n_nodes();
        if connectivity.len() % k != 0 {
            return Err(CoreError::invalid("vtk.connectivity", format!("length not a multiple of {k}")));
        }
        if let Some(&n) = connectivity.iter().find(|&&n| n >= self.points.len()) {
            return Err(CoreError::invalid(
                "vtk.connectivity",
                format!("node {n} out of range ({} points)", self.points.len()),
            ));
        }
        for cell in connectivity.chunks(k) {
            self.connectivity.extend_from_slice(cell);
            self.offsets.push(self.connectivity.len());
            self.types.push(kind.id());
        }
        Ok(())
    }

    /// The `.vtu` document; checks every array's length first.
    pub fn to_xml(&self) -> Result<String, CoreError> {
        let (np, nc) = (self.points.len(), self.types.len());
        for (arrays, n, what) in [(&self.point_data, np, "point"), (&self.cell_data, nc, "cell")] {
            for a in arrays {
                if a.components == 0 || a.len() != n * a.components {
                    return Err(CoreError::invalid(
                        &format!("vtk.{what}_data.{}", a.name),
                        format!("{} values for {n} {what}s × {} components", a.len(), a.components),
                    ));
                }
            }
        }
        let mut s = String::with_capacity(64 * (np + nc) + 1024);
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
        s.push_str("<UnstructuredGrid>\n");
        let _ = writeln!(s, "<Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">");
        s.push_str("<Points>\n");
        let pts: Vec<f64> = self.points.iter().flatten().copied().collect();
        write_array(&mut s, &DataArray::f64("Points", 3, pts));
        s.push_str("</Points>\n<Cells>\n");
        let conn = self.connectivity.iter().map(|&c| c as i64);
        write_ints(&mut s, "connectivity", "Int64", 1, conn);
        write_ints(&mut s, "offsets", "Int64", 1, self.offsets.iter().map(|&c| c as i64));
        write_ints(&mut s, "types", "UInt8", 1, self.types.iter().map(|&c| c as i64));
        s.push_str("</Cells>\n");
        for (tag, arrays) in [("PointData", &self.point_data), ("CellData", &self.cell_data)] {
            let _ = writeln!(s, "<{tag}>");
            for a in arrays {
                write_array(&mut s, a);
            }
            let _ = writeln!(s, "</{tag}>");
        }
        s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
        Ok(s)
    }
}

fn escape(name: &str) -> String {
    name.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

fn write_array(s: &mut String, a: &DataArray) {
    match &a.values {
        Values::F64(v) => {
            let _ = writeln!(
                s,
                "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">",
                escape(&a.name),
                a.components
            );
            for row in v.chunks(a.components.max(1) * 4) {
                for (i, x) in row.iter().enumerate() {
                    if i > 0 {
                        s.push(' ');
                    }
                    // VTK cannot parse "inf"/"NaN" as Rust writes them; they never reach a file
                    // (runs stop on non-finite values), but keep the document parseable anyway
                    if x.is_finite() {
                        let _ = write!(s, "{x:?}");
                    } else {
                        s.push_str(if x.is_nan() {
                            "nan"
                        } else if *x > 0.0 {
                            "inf"
                        } else {
                            "-inf"
                        });
                    }
                }
                s.push('\n');
            }
            s.push_str("</DataArray>\n");
        }
        Values::I32(v) => write_ints(s, &a.name, "Int32", a.components, v.iter().map(|&c| c as i64)),
    }
}

fn write_ints(s: &mut String, name: &str, ty: &str, components: usize, v: impl Iterator<Item = i64>) {
    let _ = writeln!(
        s,
        "<DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{components}\" format=\"ascii\">",
        escape(name)
    );
    for (i, x) in v.enumerate() {
        if i > 0 {
            s.push(if i % 16 == 0 { '\n' } else { ' ' });
        }
        let _ = write!(s, "{x}");
    }
    s.push_str("\n</DataArray>\n");
}

/// One frame of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PvdEntry {
    /// Simulated time (s).
    pub time: f64,
    /// File, relative to the `.pvd`.
    pub file: String,
}

/// The `.pvd` collection document of `entries`.
pub fn pvd_xml(entries: &[PvdEntry]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for e in entries {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
            e.time,
            escape(&e.file)
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

/// Reads a `.vtu` document as written by [`UnstructuredGrid::to_xml`] (ASCII arrays): parses
/// the XML (rejecting a malformed document), and checks the array lengths against the piece's
/// point and cell counts. For post-processing and for checking written files.
pub fn read_vtu(text: &str) -> Result<UnstructuredGrid, CoreError> {
    let bad = |reason: String| CoreError::invalid("vtu", reason);
    let doc = roxmltree::Document::parse(text).map_err(|e| bad(format!("malformed XML: {e}")))?;
    let root = doc.root_element();
    if root.tag_name().name() != "VTKFile" || root.attribute("type") != Some("UnstructuredGrid") {
        return Err(bad("not a VTKFile of type UnstructuredGrid".into()));
    }
    let piece =
        root.descendants().find(|n| n.has_tag_name("Piece")).ok_or_else(|| bad("no <Piece>".into()))?;
    let count = |name: &str| -> Result<usize, CoreError> {
        piece
            .attribute(name)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad(format!("<Piece> lacks a valid {name}")))
    };
    let (np, nc) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let array = |node: roxmltree::Node| -> Result<DataArray, CoreError> {
        let name = node.attribute("Name").unwrap_or("").to_string();
        if node.attribute("format") != Some("ascii") {
            return Err(bad(format!("array {name}: only ascii arrays are read")));
        }
        let components: usize =
            node.attribute("NumberOfComponents").and_then(|v| v.parse().ok()).unwrap_or(1);
        let body = node.text().unwrap_or("");
        let values = match node.attribute("type") {
            Some("Float64") | Some("Float32") => Values::F64(
                body.split_ascii_whitespace()
                    .map(|t| {
                        t.parse::<f64>().map_err(|_| bad(format!("array {name}: `{t}` is not a number")))
                    })
                    .collect::<Result<_, _>>()?,
            ),
            Some(_) => Values::I32(
                body.split_ascii_whitespace()
                    .map(|t| t.parse::<i64>().ok().and_then(|v| i32::try_from(v).ok()))
                    .collect::<Option<_>>()
                    .ok_or_else(|| bad(format!("array {name}: not a list of integers")))?,
            ),
            None => return Err(bad(format!("array {name}: no type"))),
        };
        Ok(DataArray { name, components, values })
    };
    let section = |tag: &str| -> Result<Vec<DataArray>, CoreError> {
        match piece.children().find(|n| n.has_tag_name(tag)) {
            Some(s) => s.children().filter(|n| n.has_tag_name("DataArray")).map(array).collect(),
            None => Ok(Vec::new()),
        }
    };
    let ints = |a: &DataArray| -> Vec<usize> {
        match &a.values {
            Values::I32(v) => v.iter().map(|&x| x.max(0) as usize).collect(),
            Values::F64(v) => v.iter().map(|&x| x.max(0.0) as usize).collect(),
        }
    };
    let points_arr = section("Points")?.into_iter().next().ok_or_else(|| bad("no <Points> array".into()))?;
    let Values::F64(p) = &points_arr.values else { return Err(bad("points are not floating point".into())) };
    if points_arr.components != 3 || p.len() != 3 * np {
        return Err(bad(format!("{} point coordinates for {np} points", p.len())));
    }
    let cells = section("Cells")?;
    let find = |name: &str| {
        cells.iter().find(|a| a.name == name).ok_or_else(|| bad(format!("<Cells> lacks the {name} array")))
    };
    let (connectivity, offsets, types) =
        (ints(find("connectivity")?), ints(find("offsets")?), ints(find("types")?));
    if offsets.len() != nc || types.len() != nc || offsets.last().copied().unwrap_or(0) != connectivity.len()
    {
        return Err(bad(format!(
            "{} offsets, {} types and {} connectivity entries for {nc} cells",
            offsets.len(),
            types.len(),
            connectivity.len()
        )));
    }
    if connectivity.iter().any(|&c| c >= np) {
        return Err(bad("connectivity refers to a point beyond NumberOfPoints".into()));
    }
    let grid = UnstructuredGrid {
        points: p.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
        connectivity,
        offsets,
        types: types.iter().map(|&t| t as u8).collect(),
        point_data: section("PointData")?,
        cell_data: section("CellData")?,
    };
    // the writer's own length checks
    grid.to_xml()?;
    Ok(grid)
}

impl UnstructuredGrid {
    /// The point data array called `name`.
    pub fn point_array(&self, name: &str) -> Option<&DataArray> {
        self.point_data.iter().find(|a| a.name == name)
    }
}
