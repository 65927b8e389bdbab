//! Tests of the MSH 4.1 import: ASCII and binary encodings, malformed and truncated files.

use std::path::Path;

use super::{parse_gmsh_msh41, read_gmsh_msh41};
use crate::FluidError;
use crate::element::ElementKind;
use crate::mesh::{Mesh, check_quality};
use proptest::prelude::*;

/// A 2 × 3 × 4 µm box split into the six Kuhn tetrahedra around its diagonal, two physical
/// surfaces (x = 0 named "inlet", x = 2 unnamed tag 20), sparse node tags in unsorted blocks,
/// an unused geometry point (tag 99) and one negatively oriented tetrahedron (tag 8).
const CUBE: &[u8] = include_bytes!("../../../tests/data/cube_6tets.msh");

fn cube_str() -> &'static str {
    std::str::from_utf8(CUBE).unwrap()
}

fn reason(r: Result<Mesh, FluidError>) -> String {
    match r {
        Err(FluidError::MeshFile { path, reason }) => {
            assert_eq!(path, "test.msh");
            reason
        }
        other => panic!("expected a MeshFile error, got {other:?}"),
    }
}

/// The same mesh as `CUBE` in the binary encoding.
fn binary_cube(big_endian: bool) -> Vec<u8> {
    enum V {
        S(u64),
        I(i32),
        D(f64),
    }
    use V::{D, I, S};
    let mut out = b"$MeshFormat\n4.1 1 8\n".to_vec();
    let push = |out: &mut Vec<u8>, vals: &[V]| {
        for v in vals {
            match (v, big_endian) {
                (S(x), false) => out.extend(x.to_le_bytes()),
                (S(x), true) => out.extend(x.to_be_bytes()),
                (I(x), false) => out.extend(x.to_le_bytes()),
                (I(x), true) => out.extend(x.to_be_bytes()),
                (D(x), false) => out.extend(x.to_le_bytes()),
                (D(x), true) => out.extend(x.to_be_bytes()),
            }
        }
    };
    push(&mut out, &[I(1)]);
    out.extend(b"\n$EndMeshFormat\n$PhysicalNames\n2\n2 10 \"inlet\"\n3 100 \"fluid\"\n$EndPhysicalNames\n");
    out.extend(b"$Entities\n");
    #[rustfmt::skip]
    push(&mut out, &[
        S(1), S(0), S(2), S(1),
        I(7), D(5.0), D(5.0), D(5.0), S(0),
        I(1), D(0.0), D(0.0), D(0.0), D(0.0), D(3.0), D(4.0), S(1), I(10), S(0),
        I(2), D(2.0), D(0.0), D(0.0), D(2.0), D(3.0), D(4.0), S(1), I(20), S(0),
        I(1), D(0.0), D(0.0), D(0.0), D(2.0), D(3.0), D(4.0), S(1), I(100), S(2), I(1), I(2),
    ]);
    out.extend(b"\n$EndEntities\n$Nodes\n");
    #[rustfmt::skip]
    push(&mut out, &[
        S(3), S(9), S(1), S(99),
        I(2), I(2), I(0), S(4), S(11), S(12), S(13), S(14),
        D(2.0), D(0.0), D(0.0), D(2.0), D(3.0), D(0.0), D(2.0), D(3.0), D(4.0), D(2.0), D(0.0), D(4.0),
        I(2), I(1), I(0), S(4), S(1), S(2), S(3), S(4),
        D(0.0), D(0.0), D(0.0), D(0.0), D(3.0), D(0.0), D(0.0), D(3.0), D(4.0), D(0.0), D(0.0), D(4.0),
        I(0), I(7), I(0), S(1), S(99), D(5.0), D(5.0), D(5.0),
    ]);
    out.extend(b"\n$EndNodes\n$Elements\n");
    #[rustfmt::skip]
    push(&mut out, &[
        S(4), S(11), S(1), S(11),
        I(0), I(7), I(15), S(1), S(1), S(99),
        I(2), I(1), I(2), S(2), S(2), S(1), S(2), S(3), S(3), S(1), S(3), S(4),
        I(2), I(2), I(2), S(2), S(4), S(11), S(12), S(13), S(5), S(11), S(13), S(14),
        I(3), I(1), I(4), S(6),
        S(6), S(1), S(11), S(12), S(13),
        S(7), S(1), S(11), S(13), S(14),
        S(8), S(1), S(2), S(12), S(13),
        S(9), S(1), S(2), S(3), S(13),
        S(10), S(1), S(4), S(14), S(13),
        S(11), S(1), S(4), S(13), S(3),
    ]);
    out.extend(b"\n$EndElements\n");
    out
}

fn check_cube(m: &Mesh) {
    assert_eq!(m.kind, ElementKind::Tet4);
    assert_eq!(m.n_nodes(), 8, "the unused geometry point is dropped");
    assert_eq!(m.n_elements(), 6);
    // renumbered in tag order 1, 2, 3, 4, 11, 12, 13, 14
    assert_eq!(m.nodes[0], [0.0, 0.0, 0.0]);
    assert_eq!(m.nodes[3], [0.0, 0.0, 4.0]);
    assert_eq!(m.nodes[4], [2.0, 0.0, 0.0]);
    assert_eq!(m.nodes[6], [2.0, 3.0, 4.0]);
    let q = check_quality(m).unwrap();
    assert!((q.volume - 24.0).abs() < 1e-12, "volume {}", q.volume);
    // tet 8 = (1, 2, 12, 13) was negative: nodes 1 and 2 swapped
    assert_eq!(m.element(2), &[0, 5, 1, 6]);
    assert_eq!(m.element(0), &[0, 4, 5, 6]);
    let names: Vec<&String> = m.node_sets.keys().collect();
    assert_eq!(names, ["inlet", "physical_20"], "only surface groups become node sets");
    assert_eq!(m.node_set("inlet").unwrap(), &vec![0, 1, 2, 3]);
    assert_eq!(m.node_set("physical_20").unwrap(), &vec![4, 5, 6, 7]);
    for &i in m.node_set("inlet").unwrap() {
        assert_eq!(m.nodes[i][0], 0.0);
    }
    for &i in m.node_set("physical_20").unwrap() {
        assert_eq!(m.nodes[i][0], 2.0);
    }
}

#[test]
fn ascii_cube_is_read_with_node_sets_and_positive_tets() {
    check_cube(&parse_gmsh_msh41(CUBE, "test.msh").unwrap());
}

#[test]
fn binary_cube_in_both_byte_orders_equals_the_ascii_one() {
    let ascii = parse_gmsh_msh41(CUBE, "test.msh").unwrap();
    for big in [false, true] {
        let m = parse_gmsh_msh41(&binary_cube(big), "test.msh").unwrap();
        check_cube(&m);
        assert_eq!(m.nodes, ascii.nodes);
        assert_eq!(m.connectivity, ascii.connectivity);
        assert_eq!(m.node_sets, ascii.node_sets);
    }
}

#[test]
fn reads_the_example_file_from_disk_and_names_a_missing_one() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    check_cube(&read_gmsh_msh41(&dir.join("cube_6tets.msh")).unwrap());
    match read_gmsh_msh41(&dir.join("no_such_file.msh")) {
        Err(FluidError::MeshFile { path, reason }) => {
            assert!(path.ends_with("no_such_file.msh"));
            assert!(reason.contains("cannot read"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_truncation_is_a_mesh_file_error() {
    let ascii_len = cube_str().trim_end().len();
    for cut in 0..ascii_len {
        reason(parse_gmsh_msh41(&CUBE[..cut], "test.msh"));
    }
    let bin = binary_cube(false);
    for cut in 0..bin.len() - 1 {
        reason(parse_gmsh_msh41(&bin[..cut], "test.msh"));
    }
}

#[test]
fn malformed_files_give_named_reasons() {
    let cube = cube_str();
    let edit = |from: &str, to: &str| {
        assert!(cube.contains(from), "{from}");
        reason(parse_gmsh_msh41(cube.replacen(from, to, 1).as_bytes(), "test.msh"))
    };
    assert!(edit("4.1 0 8", "2.2 0 8").contains("version 2.2"));
    assert!(edit("4.1 0 8", "4.1 7 8").contains("file type 7"));
    // a hexahedron block among the tetrahedra
    let r = edit("3 1 4 6\n", "3 1 5 6\n");
    assert!(r.contains("unsupported element type 5 (8-node hexahedron)"), "{r}");
    assert!(edit("11 1 4 13 3\n", "11 1 4 13 42\n").contains("node 42"));
    assert!(edit("11 1 4 13 3\n", "11 1 4 4 3\n").contains("tetrahedron 11 is degenerate"));
    assert!(edit("3 9 1 99\n", "3 18446744073709551615 1 99\n").contains("exceeds"));
    assert!(edit("3 9 1 99\n", "3 10 1 99\n").contains("announces 10"));
    assert!(edit("2 1 0 4\n1\n", "2 1 0 4\n12\n").contains("node tag 12 defined twice"));
    assert!(edit("0 0 4\n0 7 0 1", "0 zero 4\n0 7 0 1").contains("found `zero`"));
    assert!(edit("2 10 \"inlet\"", "2 10 \"inlet").contains("unterminated"));
    assert!(edit("$EndEntities", "$EndEntitie").contains("$EndEntities"));
    assert!(edit("$MeshFormat", "$Mesh").contains("$MeshFormat"));
    // a named surface group without elements
    let r = edit("2\n2 10 \"inlet\"\n3 100", "3\n2 10 \"inlet\"\n2 30 \"outlet\"\n3 100");
    assert!(r.contains("`outlet`"), "{r}");
    // no tetrahedra: only the surface blocks
    let surf = cube.replacen("4 11 1 11", "3 5 1 5", 1).replace(
        "3 1 4 6\n6 1 11 12 13\n7 1 11 13 14\n8 1 2 12 13\n9 1 2 3 13\n10 1 4 14 13\n11 1 4 13 3\n",
        "",
    );
    assert!(reason(parse_gmsh_msh41(surf.as_bytes(), "test.msh")).contains("no 4-node tetrahedra"));
    for junk in [&b""[..], b"\n\n", b"hello", b"$MeshFormat\n", b"\xff\xfe$MeshFormat"] {
        reason(parse_gmsh_msh41(junk, "test.msh"));
    }
}

#[test]
fn second_order_surfaces_in_a_group_are_rejected_but_free_ones_ignored() {
    let cube = cube_str();
    // the unnamed group's surface as 6-node triangles (extra node tags are defined ones)
    let tri6 = cube.replacen("2 2 2 2\n4 11 12 13\n5 11 13 14\n", "2 2 9 1\n4 11 12 13 14 1 2\n", 1);
    let tri6 = tri6.replacen("4 11 1 11", "4 10 1 11", 1);
    let r = reason(parse_gmsh_msh41(tri6.as_bytes(), "test.msh"));
    assert!(r.contains("element type 9"), "{r}");
    // without its physical group, the same block is skipped
    let free = tri6.replacen("2 2 0 0 2 3 4 1 20 0", "2 2 0 0 2 3 4 0 0", 1);
    let m = parse_gmsh_msh41(free.as_bytes(), "test.msh").unwrap();
    assert_eq!(m.node_sets.keys().collect::<Vec<_>>(), ["inlet"]);
    assert_eq!(m.n_elements(), 6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    #[test]
    fn corrupted_bytes_never_panic(edits in proptest::collection::vec((0usize..10_000, any::<u8>()), 1..4),
                                   binary in any::<bool>()) {
        let mut bytes = if binary { binary_cube(false) } else { CUBE.to_vec() };
        for (pos, b) in edits {
            let n = bytes.len();
            bytes[pos % n] = b;
        }
        if let Ok(m) = parse_gmsh_msh41(&bytes, "test.msh") {
            prop_assert!(check_quality(&m).is_ok());
            prop_assert!(m.connectivity.iter().all(|&i| i < m.n_nodes()));
        }
    }
}
