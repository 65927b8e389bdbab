//! The viscosity contrast on the prepared operator (a cell's cytoplasm): layered Couette flow
//! against the series viscosity H/µ_eff = Σ h_k/µ_k, exact where the layers follow the
//! elements and first order in h where a layer's face cuts them (volume-fraction viscosity);
//! the response of the contrasted operator is the difference of two solves; bad values are
//! refused by name.

use ifem_fluid::observables::couette_effective_viscosity;
use ifem_fluid::{
    BoundaryConditions, BoxMesh, FluidError, FluidParams, SolverKind, SolverOptions, StokesFlow,
};

const L: [f64; 3] = [32.0, 20.0, 10.0];
const U0: f64 = 5.0;
const MU: f64 = 1e-3;

/// The gap on `ny` element layers, the viscous term in the symmetric-gradient form.
fn flow(ny: usize) -> StokesFlow {
    flow_in(ny, true)
}

fn flow_in(ny: usize, symmetric_stress: bool) -> StokesFlow {
    flow_with(ny, symmetric_stress, &SolverOptions::default())
}

fn flow_with(ny: usize, symmetric_stress: bool, solver: &SolverOptions) -> StokesFlow {
    let mesh = BoxMesh::centered(L, [4, ny, 2]).unwrap().build();
    let bc = BoundaryConditions::couette_box(U0, [16.0, 0.0, 0.0]);
    let params = FluidParams { symmetric_stress, ..Default::default() };
    StokesFlow::new(mesh, bc, params, None, solver).unwrap()
}

fn mu_eff(flow: &mut StokesFlow) -> (f64, usize) {
    let f = flow.solve(None).unwrap();
    let top = flow.disc.reaction_on(&f, "y+").unwrap();
    let bottom = flow.disc.reaction_on(&f, "y-").unwrap();
    (couette_effective_viscosity(top[0], bottom[0], 10.0, L[0] * L[2], U0), f.stats.iterations)
}

/// κ_e = (λ − 1) µ φ_e for the slab |y| < a, φ_e the part of the element's height inside it.
fn slab(flow: &StokesFlow, a: f64, lambda: f64) -> Vec<(usize, f64)> {
    let mesh = &flow.disc.mesh;
    (0..mesh.n_elements())
        .filter_map(|e| {
            let ys = mesh.element(e).iter().map(|&n| mesh.nodes[n][1]);
            let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
            let phi = ((hi.min(a) - lo.max(-a)) / (hi - lo)).clamp(0.0, 1.0);
            (phi > 0.0).then_some((e, (lambda - 1.0) * MU * phi))
        })
        .collect()
}

/// The series viscosity of the slab |y| < a at µ_in = λµ in the 20 µm gap.
fn series(a: f64, lambda: f64) -> f64 {
    L[1] / ((L[1] - 2.0 * a) / MU + 2.0 * a / (lambda * MU))
}

#[test]
fn a_contrast_on_element_layers_gives_the_series_viscosity_on_both_paths() {
    let iterative = SolverOptions { kind: SolverKind::Iterative, ..Default::default() };
    let mut krylov = flow_with(10, true, &iterative);
    let mut flow = flow(10);
    for lambda in [0.2, 5.0] {
        let kappa = slab(&flow, 4.0, lambda);
        assert_eq!(kappa.len(), 4 * 4 * 2, "4 of 10 layers");
        flow.set_viscosity_contrast(&kappa).unwrap();
        assert_eq!(flow.contrast_elements(), 32);
        let (mu, iterations) = mu_eff(&mut flow);
        let exact = series(4.0, lambda);
        assert!((mu / exact - 1.0).abs() < 1e-8, "λ = {lambda}: µ_eff = {mu}, series {exact}");
        assert_eq!(iterations, 0, "the direct path refactors the contrasted operator");
        // the iterative path: FGMRES on the contrasted operator with the plasma's preconditioner
        krylov.set_viscosity_contrast(&kappa).unwrap();
        let (mu, iterations) = mu_eff(&mut krylov);
        assert!((mu / exact - 1.0).abs() < 1e-7 && iterations > 0, "λ = {lambda}: {mu}, {iterations}");
    }
    flow.set_viscosity_contrast(&[]).unwrap();
    let (mu, iterations) = mu_eff(&mut flow);
    assert!((mu / MU - 1.0).abs() < 1e-10 && iterations == 0, "plasma again: {mu}, {iterations}");
    // the Laplacian form: the same plasma, and the same series above λ = ½
    let mut laplacian = flow_in(10, false);
    assert!((mu_eff(&mut laplacian).0 / MU - 1.0).abs() < 1e-10);
    laplacian.set_viscosity_contrast(&slab(&laplacian, 4.0, 5.0)).unwrap();
    assert!((mu_eff(&mut laplacian).0 / series(4.0, 5.0) - 1.0).abs() < 1e-8);
}

#[test]
fn a_contrast_cutting_the_elements_converges_at_first_order() {
    // the face a = 3 µm halves an element layer on every mesh (h = 2, 2/3, 2/9 µm), so the
    // error constant stays the same and the order shows
    let (a, lambda) = (3.0, 0.2);
    let exact = series(a, lambda);
    let errors: Vec<f64> = [10, 30, 90]
        .iter()
        .map(|&ny| {
            let mut flow = flow(ny);
            let kappa = slab(&flow, a, lambda);
            flow.set_viscosity_contrast(&kappa).unwrap();
            (mu_eff(&mut flow).0 / exact - 1.0).abs()
        })
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).ln() / 3f64.ln()).collect();
    // the cut layer's arithmetic mean of µ against the harmonic one the series needs: O(h)
    assert!(errors[2] < 0.02, "errors {errors:?}");
    assert!(orders.iter().all(|&p| (0.9..1.1).contains(&p)), "errors {errors:?}, orders {orders:?}");
}

#[test]
fn the_response_with_a_contrast_is_the_difference_of_two_solves() {
    let mut flow = flow(10);
    let kappa = slab(&flow, 4.0, 0.2);
    flow.set_viscosity_contrast(&kappa).unwrap();
    let nodes = flow.disc.mesh.n_nodes();
    let mut loads = vec![[0.0; 3]; nodes];
    let center = (0..nodes)
        .min_by(|&i, &j| {
            let d = |k: usize| flow.disc.mesh.nodes[k].iter().map(|c| c * c).sum::<f64>();
            d(i).total_cmp(&d(j))
        })
        .unwrap();
    let center = flow.disc.dofs.master[center];
    loads[center] = [3.0, -1.0, 0.5];
    let response = flow.plain_response(&loads, 1).unwrap();
    let with = flow.solve(Some(&loads)).unwrap();
    let without = flow.solve(None).unwrap();
    let scale = response.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0);
    for (n, r) in response.iter().enumerate() {
        for (c, rc) in r.iter().enumerate() {
            let d = with.velocity[n][c] - without.velocity[n][c];
            assert!((d - rc).abs() < 1e-7 * scale, "node {n}: {d} against {rc}");
        }
    }
}

#[test]
fn a_contrast_leaving_no_positive_viscosity_is_refused_by_name() {
    let mut flow = flow(10);
    let mut laplacian = flow_in(10, false);
    for (symmetric, kappa) in [(true, -MU), (true, -2.0 * MU), (true, f64::NAN), (false, -0.5 * MU)] {
        let f = if symmetric { &mut flow } else { &mut laplacian };
        match f.set_viscosity_contrast(&[(0, kappa)]) {
            Err(FluidError::InvalidParameter { field, .. }) => assert_eq!(field, "viscosity contrast"),
            other => panic!("κ = {kappa}: {other:?}"),
        }
    }
    assert!(laplacian.set_viscosity_contrast(&[(0, -0.4 * MU)]).is_ok());
    let n = flow.disc.mesh.n_elements();
    assert!(flow.set_viscosity_contrast(&[(n, 0.0)]).is_err());
    assert_eq!(flow.contrast_elements(), 0, "a refused contrast sets nothing");
}

#[test]
fn a_contrast_within_the_lag_of_the_one_in_use_keeps_it() {
    let mut flow = flow(10);
    assert!(flow.set_viscosity_contrast_within(&slab(&flow, 4.0, 0.2), 0.05).unwrap(), "none in use: set");
    let exact = series(4.0, 0.2);
    // the slab's faces 0.1 µm out: a share 2 · 8 · 0.05 / 32 = 0.025 of the contrast's weight
    let moved = slab(&flow, 4.1, 0.2);
    assert!(!flow.set_viscosity_contrast_within(&moved, 0.05).unwrap(), "within 0.05: kept");
    assert!((mu_eff(&mut flow).0 / exact - 1.0).abs() < 1e-8, "the contrast in use is the first");
    assert!(flow.set_viscosity_contrast_within(&moved, 0.02).unwrap(), "beyond 0.02: set");
    let (mu, _) = mu_eff(&mut flow);
    assert!(1.0 - mu / exact > 1e-4, "the moved slab is thicker, and more fluid: {mu} against {exact}");
    assert_eq!(flow.contrast_elements(), 48, "6 of 10 layers now");
    for delta in [-0.1, f64::NAN] {
        match flow.set_viscosity_contrast_within(&moved, delta) {
            Err(FluidError::InvalidParameter { field, .. }) => assert_eq!(field, "viscosity contrast lag"),
            other => panic!("δ = {delta}: {other:?}"),
        }
    }
}
