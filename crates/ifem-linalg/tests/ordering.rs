//! Nested dissection against faer's approximate minimum degree (same solution, less fill on 3D
//! grids like the fluid's meshes, bad orders refused), and the memory check of a factor judged
//! from the same symbolic analysis.

use ifem_linalg::ordering::nested_dissection;
use ifem_linalg::{DirectOptions, DirectSolver, FactorKind, LinalgError, model};

/// The node (lexicographic on the `m³` grid) of every unknown of [`model::stokes_saddle_point`]:
/// each node's unknowns end with its pressure.
fn saddle_points(sp: &model::SaddlePoint, m: usize) -> (Vec<Option<usize>>, Vec<[f64; 3]>) {
    let mut node = 0;
    let mut point = Vec::with_capacity(sp.is_pressure.len());
    for &p in &sp.is_pressure {
        point.push(Some(node));
        if p {
            node += 1;
        }
    }
    let coords =
        (0..m * m * m).map(|i| [(i % m) as f64, ((i / m) % m) as f64, (i / (m * m)) as f64]).collect();
    (point, coords)
}

fn factor(a: &ifem_linalg::CsMat<f64>, ordering: Option<Vec<usize>>) -> DirectSolver {
    DirectSolver::new(a, FactorKind::Ldlt, DirectOptions { ordering, ..Default::default() }).unwrap()
}

#[test]
fn nested_dissection_solves_the_same_system_with_less_fill_than_amd() {
    let n = 16;
    let sp = model::stokes_saddle_point(n, 0.1, true);
    let (point, coords) = saddle_points(&sp, n + 2);
    let order = nested_dissection(&sp.matrix, &point, &coords).unwrap();
    let (amd, nd) = (factor(&sp.matrix, None), factor(&sp.matrix, Some(order)));
    let (f_amd, f_nd) = (amd.stats().factor_nnz.unwrap(), nd.stats().factor_nnz.unwrap());
    println!("factor entries: AMD {f_amd}, nested dissection {f_nd}");
    assert!((f_nd as f64) < 0.9 * f_amd as f64, "nested dissection {f_nd} vs AMD {f_amd}");
    // quasi-definite: the same inertia whatever the order
    assert_eq!(nd.stats().negative_pivots, Some(sp.n_pressure));
    let b: Vec<f64> = (0..sp.matrix.rows()).map(|i| ((i * 37) % 101) as f64 / 101.0 - 0.5).collect();
    let (mut x_amd, mut x_nd) = (b.clone(), b.clone());
    amd.solve_in_place(&mut x_amd).unwrap();
    nd.solve_in_place(&mut x_nd).unwrap();
    let size = x_amd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = x_amd.iter().zip(&x_nd).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    assert!(diff <= 1e-10 * size, "solutions differ by {diff:e} (size {size:e})");
}

#[test]
fn an_order_that_is_not_a_permutation_is_refused() {
    let sp = model::stokes_saddle_point(3, 0.1, true);
    let n = sp.matrix.rows();
    let mut order: Vec<usize> = (0..n).collect();
    order[1] = 0;
    for bad in [order, (0..n - 1).collect()] {
        let r = DirectSolver::new(
            &sp.matrix,
            FactorKind::Ldlt,
            DirectOptions { ordering: Some(bad), ..Default::default() },
        );
        assert!(matches!(r, Err(LinalgError::InvalidOption(_))), "{:?}", r.err());
    }
}

#[test]
fn a_factor_larger_than_the_memory_available_is_refused_before_it_is_allocated() {
    let sp = model::stokes_saddle_point(8, 0.1, true);
    let d = DirectSolver::analyze(&sp.matrix, FactorKind::Ldlt, DirectOptions::default()).unwrap();
    let bytes = d.stats().factor_bytes.unwrap() as u64;
    assert!(bytes > 0);
    match d.check_memory_within(Some(bytes)) {
        Err(LinalgError::FactorTooLarge { needed, available }) => {
            assert_eq!((needed, available), (bytes, bytes));
            let text = LinalgError::FactorTooLarge { needed, available }.to_string();
            assert!(text.contains("iterative"), "{text}");
        }
        other => panic!("a factor as large as the memory was accepted: {other:?}"),
    }
    d.check_memory_within(Some(2 * bytes)).unwrap();
    d.check_memory_within(None).unwrap();
    // this machine has room for it: the symbolic analysis did not allocate the factor, the
    // numeric factorization does
    let mut d = d;
    d.check_memory().unwrap();
    d.refactor(&sp.matrix).unwrap();
    let mut x = vec![1.0; sp.matrix.rows()];
    d.solve_in_place(&mut x).unwrap();
    assert!(x.iter().all(|v| v.is_finite()));
}
