//! The rigid tie: a ball of nodes tied to one rigid body in plane Couette flow turns at half the
//! shear rate (a free sphere in simple shear, ω = ½ ∇×u) and moves rigidly; a zero tie changes
//! nothing.

use ifem_fluid::tie::{RigidTie, TiePoint};
use ifem_fluid::{BoundaryConditions, BoxMesh, FluidParams, SolverOptions, StokesFlow};

fn setup() -> StokesFlow {
    let mesh = BoxMesh::centered([12.0, 12.0, 12.0], [12, 12, 12]).unwrap().build();
    // walls y = ±6 at ±6 µm/s: γ̇ = 1 1/s
    let bc = BoundaryConditions::couette_box(6.0, [0.0, 0.0, 0.0]);
    StokesFlow::new(mesh, bc, FluidParams::default(), None, &SolverOptions::default()).unwrap()
}

/// The box is [0, 12] × [−6, 6] × [−6, 6]: the ball sits at its centre.
const CENTRE: [f64; 3] = [6.0, 0.0, 0.0];

fn ball_tie(flow: &StokesFlow, radius: f64, stiffness: f64) -> RigidTie {
    let points = flow
        .disc
        .mesh
        .nodes
        .iter()
        .enumerate()
        .map(|(j, x)| (j, [x[0] - CENTRE[0], x[1] - CENTRE[1], x[2] - CENTRE[2]]))
        .filter(|(_, r)| r.iter().map(|a| a * a).sum::<f64>() <= radius * radius)
        .map(|(j, arm)| TiePoint { body: 0, arm, stiffness, weights: vec![(j, 1.0)] })
        .collect();
    RigidTie { bodies: 1, points }
}

#[test]
fn a_tied_ball_turns_at_half_the_shear_rate_and_moves_rigidly() {
    let mut flow = setup();
    let tie = ball_tie(&flow, 2.5, 1e3);
    assert!(tie.points.len() > 50, "{} points", tie.points.len());
    flow.set_added_terms_tied(&[], &tie).unwrap();
    let f = flow.solve(None).unwrap();
    let body = flow.tied_body_velocities().unwrap().to_vec();
    let (v, omega) = ([body[0], body[1], body[2]], [body[3], body[4], body[5]]);
    // u = γ̇ y x̂ has ω = ½ ∇×u = −γ̇/2 ẑ; the ball sits where the flow is at rest
    eprintln!("Ω = {omega:?}, V = {v:?}");
    assert!((omega[2] + 0.5).abs() < 0.03, "Ω = {omega:?}");
    assert!(omega[0].abs() < 1e-6 && omega[1].abs() < 1e-6, "Ω = {omega:?}");
    assert!(v.iter().all(|c| c.abs() < 1e-6), "V = {v:?}");
    // every tied node moves with the body (penalty 1e3 against viscous 1e-3: 1e-5 of U = 6)
    let worst = tie
        .points
        .iter()
        .map(|p| {
            let u = f.velocity[p.weights[0].0];
            let r = p.arm;
            let rigid = [
                v[0] + omega[1] * r[2] - omega[2] * r[1],
                v[1] + omega[2] * r[0] - omega[0] * r[2],
                v[2] + omega[0] * r[1] - omega[1] * r[0],
            ];
            (0..3).map(|a| (u[a] - rigid[a]).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "largest deviation from the rigid motion {worst} µm/s");
    // a rigid inclusion stiffens the suspension: the wall force rises
    let top = flow.disc.reaction_on(&f, "y+").unwrap()[0];
    let mut plain = setup();
    let p = plain.solve(None).unwrap();
    let top0 = plain.disc.reaction_on(&p, "y+").unwrap()[0];
    assert!(top.abs() > top0.abs() * 1.01, "wall force {top} vs plain {top0}");
}

#[test]
fn a_zero_tie_changes_nothing_and_bad_ties_are_refused() {
    let mut flow = setup();
    let plain = flow.solve(None).unwrap();
    // a negligible tie (1e-9 against the viscous 1e-3 pN·s/µm) leaves the flow as it was
    let tie = ball_tie(&flow, 2.5, 1e-9);
    flow.set_added_terms_tied(&[], &tie).unwrap();
    let f = flow.solve(None).unwrap();
    let diff =
        f.velocity.iter().zip(&plain.velocity).flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()));
    assert!(diff.fold(0.0, f64::max) < 1e-5);
    // a body held by fewer than three points has no rotation to solve for
    let mut two = ball_tie(&flow, 2.5, 1.0);
    two.points.truncate(2);
    let e = flow.set_added_terms_tied(&[], &two).unwrap_err().to_string();
    assert!(e.contains("rigid tie") && e.contains("body 0"), "{e}");
    // a tie to a wall node, a bad body and a NaN are refused with the field named
    let wall = flow.disc.mesh.nodes.iter().position(|x| (x[1] - 6.0).abs() < 1e-12).unwrap();
    for bad in [
        TiePoint { body: 0, arm: [0.0; 3], stiffness: 1.0, weights: vec![(wall, 1.0)] },
        TiePoint { body: 3, arm: [0.0; 3], stiffness: 1.0, weights: vec![(0, 1.0)] },
        TiePoint { body: 0, arm: [f64::NAN, 0.0, 0.0], stiffness: 1.0, weights: vec![(0, 1.0)] },
    ] {
        let t = RigidTie { bodies: 1, points: vec![bad] };
        let e = flow.set_added_terms_tied(&[], &t).unwrap_err().to_string();
        assert!(e.contains("rigid tie"), "{e}");
    }
}

#[test]
fn the_augmented_operator_is_the_hessian_of_the_tie_energy() {
    use ifem_fluid::dofmap::Dof;
    let flow = setup();
    // a few points with several weights each, two bodies
    let mut points = Vec::new();
    let free_nodes: Vec<usize> = (0..flow.disc.mesh.n_nodes())
        .filter(|&j| {
            flow.disc.dofs.master[j] == j && (0..3).all(|c| matches!(flow.disc.dofs.dof(j, c), Dof::Free(_)))
        })
        .collect();
    for i in 0..40 {
        let weights = (0..5)
            .map(|k| (free_nodes[(37 * i + 11 * k) % free_nodes.len()], 0.1 + 0.05 * k as f64))
            .collect();
        let arm = [(i as f64 * 0.37).sin(), (i as f64 * 0.71).cos(), 0.3 * (i % 5) as f64 - 0.6];
        points.push(TiePoint { body: i % 2, arm, stiffness: 1.0 + (i % 3) as f64, weights });
    }
    let tie = RigidTie { bodies: 2, points };
    let k = flow.operator();
    let (a, scale) = tie.augment(k, &flow.disc.dofs);
    let n = k.rows();
    let x: Vec<f64> = (0..a.rows()).map(|i| ((i as f64) * 0.618).fract() - 0.5).collect();
    let quad = |m: &ifem_linalg::CsMat<f64>, v: &[f64]| -> f64 {
        m.iter().map(|(val, (r, c))| v[r] * val * v[c]).sum()
    };
    // energy: xᵀKx + 2 E(u, V) with V = S y
    let u = |j: usize, c: usize| match flow.disc.dofs.dof(j, c) {
        Dof::Free(i) => x[i],
        Dof::Fixed(_) => 0.0,
    };
    let mut e = 0.0;
    for p in &tie.points {
        let b = 6 * p.body;
        let v: Vec<f64> = (0..6).map(|q| scale[b + q] * x[n + b + q]).collect();
        let r = p.arm;
        let rigid = [
            v[0] + v[4] * r[2] - v[5] * r[1],
            v[1] + v[5] * r[0] - v[3] * r[2],
            v[2] + v[3] * r[1] - v[4] * r[0],
        ];
        for (c, rc) in rigid.iter().enumerate() {
            let wu: f64 = p.weights.iter().map(|&(j, w)| w * u(j, c)).sum();
            e += 0.5 * p.stiffness * (wu - rc).powi(2);
        }
    }
    let lhs = quad(&a, &x);
    let rhs = quad(k, &x[..n]) + 2.0 * e;
    assert!((lhs - rhs).abs() < 1e-10 * rhs.abs().max(1.0), "{lhs} vs {rhs}");
}

/// While a tie is set the plain operator's factor is freed (the tied one is solved instead), and
/// clearing the tie refactors it: the plain solve is the same as before the tie.
#[test]
fn the_plain_factor_is_freed_while_tied_and_restored_after() {
    let mut flow = setup();
    let before = flow.solve(None).unwrap();
    let factored = |f: &StokesFlow| match f.linear_solver() {
        ifem_fluid::solver::LinearSolver::Direct(d) => d.is_factored(),
        _ => panic!("the test's box is solved directly"),
    };
    assert!(factored(&flow));
    flow.set_added_terms_tied(&[], &ball_tie(&flow, 2.5, 1e3)).unwrap();
    assert!(!factored(&flow), "the plain factor is kept while the tie is solved");
    flow.solve(None).unwrap();
    flow.set_added_terms(&[], &[]).unwrap();
    assert!(factored(&flow));
    let after = flow.solve(None).unwrap();
    let diff = after.free.iter().zip(&before.free).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let scale = before.free.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(diff <= 1e-12 * scale, "plain solve moved by {diff} (scale {scale})");
}

/// The local problem around a node converges to the whole operator's response as its rings
/// grow, and is the whole operator's response once it covers every unknown.
#[test]
fn a_local_problem_approaches_the_whole_response_and_is_it_when_it_covers_everything() {
    use ifem_fluid::problem::LocalStokes;
    let flow = setup();
    let nodes = flow.disc.mesh.n_nodes();
    let centre = (0..nodes)
        .min_by(|&a, &b| {
            let d = |n: usize| (0..3).map(|k| (flow.disc.mesh.nodes[n][k] - CENTRE[k]).powi(2)).sum::<f64>();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let mut loads = vec![[0.0; 3]; nodes];
    loads[centre] = [1.0, 0.5, 0.0];
    let whole = flow.plain_response(&loads, 1).unwrap();
    let error = |rings: usize| {
        let local = LocalStokes::new(&flow, &[centre], rings).unwrap();
        let v = local.response(&flow, &loads, 1).unwrap();
        let e = (0..3).map(|a| (v[centre][a] - whole[centre][a]).powi(2)).sum::<f64>().sqrt();
        (e / (0..3).map(|a| whole[centre][a].powi(2)).sum::<f64>().sqrt(), local.len())
    };
    let (e1, n1) = error(1);
    let (e3, n3) = error(3);
    let (e5, n5) = error(5);
    let (e12, n12) = error(12);
    eprintln!(
        "relative error of the self-response: 1 ring {e1:.2e} ({n1} unknowns), 3 {e3:.2e} ({n3}), 5 {e5:.2e} ({n5}), 12 {e12:.2e} ({n12})"
    );
    assert!(n1 < n3 && n3 < n5 && n5 < n12);
    // the near field is most of it, and the rest falls as the cavity's walls recede (a
    // Stokeslet's 1/r: measured 8.3 % / 4.5 % at 1 / 3 rings)
    assert!(e1 < 0.15 && e3 < 0.7 * e1 && e5 < 0.8 * e3, "{e1} {e3} {e5}");
    assert_eq!(n12, flow.disc.dofs.n_free, "12 rings cover the 12³ box from its centre");
    assert!(e12 < 1e-10, "{e12}");
    // a seed outside the mesh is refused, naming the field
    let err = LocalStokes::new(&flow, &[nodes], 1).unwrap_err().to_string();
    assert!(err.contains("seeds"), "{err}");
}
