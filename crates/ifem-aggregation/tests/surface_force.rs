//! Surface force (eq. 15) tests: gradient, Newton's third law, invariances, flat-patch
//! convergence, periodic images, cell list vs brute force, Jacobian, parallel == serial, errors.

#![allow(clippy::needless_range_loop)] // component loops over 3-vectors read clearer indexed

use ifem_aggregation::{
    AggregationError, InteractionRange, Morse, Periodicity, Surface, SurfaceForceOptions, SurfaceInteraction,
    pairs_within, pairs_within_brute_force,
};
use proptest::prelude::*;

fn cg() -> Morse {
    InteractionRange::CoarseGrained { width_um: 0.3 }.apply(&Morse::paper()).unwrap()
}

fn interaction(periodicity: Periodicity, parallel: bool) -> SurfaceInteraction<Morse> {
    let m = cg();
    SurfaceInteraction::new(m, SurfaceForceOptions { cutoff: m.suggested_cutoff(), periodicity, parallel })
        .unwrap()
}

/// Small deterministic pseudo-random generator (xorshift) for reproducible test inputs.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Two "cells": clouds of nodes in two slabs separated by ~0.15–0.45 µm, plus a third cell.
fn random_cells(seed: u64, n_per_cell: usize) -> (Vec<[f64; 3]>, Vec<f64>, Vec<usize>) {
    let mut rng = Rng(seed);
    let mut pts = Vec::new();
    let mut areas = Vec::new();
    let mut ids = Vec::new();
    for cell in 0..3usize {
        for _ in 0..n_per_cell {
            let y0 = 0.3 * cell as f64;
            pts.push([0.8 * rng.next(), y0 + 0.1 * rng.next(), 0.8 * rng.next() + 0.2 * cell as f64]);
            areas.push(0.005 + 0.01 * rng.next());
            ids.push(cell);
        }
    }
    (pts, areas, ids)
}

#[test]
fn force_is_minus_energy_gradient() {
    let si = interaction(Periodicity::none(), false);
    let (pts, areas, ids) = random_cells(7, 25);
    let out = si.compute(&Surface::new(&pts, &areas, &ids)).unwrap();
    assert!(out.n_pairs > 100, "test needs interacting pairs: {}", out.n_pairs);
    let h = 1e-6;
    let mut worst = 0.0f64;
    let scale = out.forces.iter().flat_map(|f| f.iter()).fold(0.0f64, |a, v| a.max(v.abs()));
    for i in (0..pts.len()).step_by(3) {
        for a in 0..3 {
            let mut p = pts.clone();
            p[i][a] += h;
            let ep = si.energy(&Surface::new(&p, &areas, &ids)).unwrap();
            p[i][a] -= 2.0 * h;
            let em = si.energy(&Surface::new(&p, &areas, &ids)).unwrap();
            let fd = -(ep - em) / (2.0 * h);
            worst = worst.max((fd - out.forces[i][a]).abs());
        }
    }
    assert!(worst < 1e-6 * scale, "worst |F + dE/dx| = {worst}, force scale {scale}");
}

#[test]
fn newtons_third_law_per_pair_of_cells() {
    let si = interaction(Periodicity::none(), true);
    let (pts, areas, ids) = random_cells(11, 30);
    // only cells 0 and 1: net force on cell 0 = − net force on cell 1
    let keep: Vec<usize> = (0..pts.len()).filter(|&i| ids[i] < 2).collect();
    let p: Vec<_> = keep.iter().map(|&i| pts[i]).collect();
    let a: Vec<_> = keep.iter().map(|&i| areas[i]).collect();
    let c: Vec<_> = keep.iter().map(|&i| ids[i]).collect();
    let out = si.compute(&Surface::new(&p, &a, &c)).unwrap();
    let mut net = [[0.0; 3]; 2];
    let mut scale = 0.0f64;
    for (f, &cell) in out.forces.iter().zip(&c) {
        for k in 0..3 {
            net[cell][k] += f[k];
            scale = scale.max(f[k].abs());
        }
    }
    for k in 0..3 {
        assert!((net[0][k] + net[1][k]).abs() < 1e-12 * scale * p.len() as f64, "{net:?}");
    }
    assert!(net[0].iter().any(|v| v.abs() > 1e-3 * scale), "the pair must actually interact");
}

fn rotate(p: [f64; 3], r: &[[f64; 3]; 3]) -> [f64; 3] {
    [
        r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2],
        r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2],
        r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2],
    ]
}

#[test]
fn translation_and_rotation_invariance() {
    let si = interaction(Periodicity::none(), true);
    let (pts, areas, ids) = random_cells(3, 30);
    let base = si.compute(&Surface::new(&pts, &areas, &ids)).unwrap();
    let shifted: Vec<_> = pts.iter().map(|p| [p[0] + 3.7, p[1] - 1.1, p[2] + 12.5]).collect();
    let t = si.compute(&Surface::new(&shifted, &areas, &ids)).unwrap();
    let (c, s) = (0.6f64, 0.8f64);
    // rotation about the axis (1,1,1)/√3 by θ with cos θ = 0.6
    let u = [1.0 / 3f64.sqrt(); 3];
    let mut r = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            let id = if a == b { 1.0 } else { 0.0 };
            let cross = match (a, b) {
                (0, 1) => -u[2],
                (0, 2) => u[1],
                (1, 0) => u[2],
                (1, 2) => -u[0],
                (2, 0) => -u[1],
                (2, 1) => u[0],
                _ => 0.0,
            };
            r[a][b] = c * id + s * cross + (1.0 - c) * u[a] * u[b];
        }
    }
    let rotated: Vec<_> = pts.iter().map(|p| rotate(*p, &r)).collect();
    let rot = si.compute(&Surface::new(&rotated, &areas, &ids)).unwrap();
    let scale = base.energy.abs();
    assert!((t.energy - base.energy).abs() < 1e-10 * scale);
    assert!((rot.energy - base.energy).abs() < 1e-10 * scale);
    assert_eq!(t.n_pairs, base.n_pairs);
    let fscale = base.forces.iter().flat_map(|f| f.iter()).fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..pts.len() {
        let fr = rotate(base.forces[i], &r);
        for k in 0..3 {
            assert!((t.forces[i][k] - base.forces[i][k]).abs() < 1e-9 * fscale);
            assert!((rot.forces[i][k] - fr[k]).abs() < 1e-9 * fscale);
        }
    }
}

/// Two parallel periodic plates of n×n nodes at gap h; returns (energy per area, traction on the
/// upper plate along +y) and the continuum values of the truncated kernel.
fn plates(n: usize, h: f64) -> ((f64, f64), (f64, f64)) {
    let l = 1.2;
    let si = interaction(Periodicity { x: Some(l), z: Some(l) }, true);
    let dx = l / n as f64;
    let mut pts = Vec::new();
    let mut ids = Vec::new();
    for (cell, (y, off)) in [(0.0, (0.0, 0.0)), (h, (0.31, 0.73))].into_iter().enumerate() {
        for a in 0..n {
            for b in 0..n {
                pts.push([(a as f64 + off.0) * dx, y, (b as f64 + off.1) * dx]);
                ids.push(cell);
            }
        }
    }
    let areas = vec![dx * dx; pts.len()];
    let out = si.compute(&Surface::new(&pts, &areas, &ids)).unwrap();
    let ty: f64 = out.tractions[n * n..].iter().map(|t| t[1]).sum::<f64>() / (n * n) as f64;
    ((out.energy / (l * l), ty), (si.kernel().plate_energy_per_area(h), si.kernel().plate_traction(h)))
}

#[test]
fn flat_patches_reproduce_phi_and_f_with_observed_order() {
    let m = cg();
    for &h in &[0.8 * m.r0, m.r0, m.r0 + 1.0 / m.beta] {
        let mut errs = Vec::new();
        for &n in &[10usize, 20, 40] {
            let ((e, t), (e_exact, t_exact)) = plates(n, h);
            errs.push(((e - e_exact).abs() / m.de, (t - t_exact).abs() / m.max_attraction()));
            // the truncated-kernel plate values are φ(h) and f(h) up to the negligible tail
            assert!((e_exact - m.energy(h)).abs() < 1e-3 * m.de);
            assert!((t_exact - m.force(h)).abs() < 1e-3 * m.max_attraction());
        }
        for k in 0..2 {
            let o_e = (errs[k].0 / errs[k + 1].0).log2();
            let o_t = (errs[k].1 / errs[k + 1].1).log2();
            eprintln!(
                "h = {h:.4}: level {k}: errors {:?} -> {:?}, orders {o_e:.2} {o_t:.2}",
                errs[k],
                errs[k + 1]
            );
            assert!(o_e >= 2.0 && o_t >= 2.0, "observed orders {o_e} {o_t} at h = {h}");
        }
        assert!(errs[2].0 < 1e-3 && errs[2].1 < 1e-3, "finest level {:?}", errs[2]);
    }
}

#[test]
fn pair_across_periodic_boundary_equals_unwrapped_pair() {
    let l = 4.0;
    let per = interaction(Periodicity { x: Some(l), z: Some(l) }, false);
    let free = interaction(Periodicity::none(), false);
    let a = [0.05, 0.0, 3.98];
    let b = [3.9, 0.12, 0.03]; // image of b near a: (-0.1, 0.12, 4.03)
    let b_unwrapped = [b[0] - l, b[1], b[2] + l];
    let areas = [0.02, 0.03];
    let ids = [0, 1];
    let p1 = per.compute(&Surface::new(&[a, b], &areas, &ids)).unwrap();
    let p2 = free.compute(&Surface::new(&[a, b_unwrapped], &areas, &ids)).unwrap();
    assert_eq!(p1.n_pairs, 1);
    assert!((p1.energy - p2.energy).abs() <= 1e-14 * p2.energy.abs());
    for i in 0..2 {
        for k in 0..3 {
            assert!((p1.forces[i][k] - p2.forces[i][k]).abs() <= 1e-12 * p2.forces[i][k].abs().max(1e-30));
        }
    }
    // and the non-periodic interaction sees nothing for the wrapped coordinates
    assert_eq!(free.compute(&Surface::new(&[a, b], &areas, &ids)).unwrap().n_pairs, 0);
    let j1 = per.jacobian(&Surface::new(&[a, b], &areas, &ids)).unwrap();
    let j2 = free.jacobian(&Surface::new(&[a, b_unwrapped], &areas, &ids)).unwrap();
    assert_eq!(j1.pairs.len(), 1);
    for r in 0..3 {
        for c in 0..3 {
            assert!(
                (j1.pairs[0].block[r][c] - j2.pairs[0].block[r][c]).abs()
                    <= 1e-12 * j2.pairs[0].block[r][c].abs().max(1e-30)
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences_of_force() {
    let si = interaction(Periodicity { x: Some(1.6), z: None }, true);
    let (pts, areas, ids) = random_cells(5, 20);
    let jac = si.jacobian(&Surface::new(&pts, &areas, &ids)).unwrap();
    assert!(!jac.pairs.is_empty());
    let h = 1e-7;
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for j in (0..pts.len()).step_by(4) {
        for b in 0..3 {
            let mut v = vec![[0.0; 3]; pts.len()];
            v[j][b] = 1.0;
            let col = jac.apply(&v).unwrap();
            let mut p = pts.clone();
            p[j][b] += h;
            let fp = si.compute(&Surface::new(&p, &areas, &ids)).unwrap().forces;
            p[j][b] -= 2.0 * h;
            let fm = si.compute(&Surface::new(&p, &areas, &ids)).unwrap().forces;
            for i in 0..pts.len() {
                for a in 0..3 {
                    let fd = (fp[i][a] - fm[i][a]) / (2.0 * h);
                    worst = worst.max((fd - col[i][a]).abs());
                    scale = scale.max(col[i][a].abs());
                }
            }
        }
    }
    assert!(scale > 0.0);
    assert!(worst < 1e-5 * scale, "worst {worst}, scale {scale}");
    // triplets assemble the same operator
    let t = jac.triplets();
    let mut v = vec![[0.0; 3]; pts.len()];
    v[1] = [0.3, -0.2, 0.5];
    v[30] = [1.0, 0.1, -0.4];
    let y = jac.apply(&v).unwrap();
    let mut y2 = vec![0.0; 3 * pts.len()];
    for (r, c, val) in t {
        y2[r] += val * v[c / 3][c % 3];
    }
    for i in 0..pts.len() {
        for a in 0..3 {
            assert!((y[i][a] - y2[3 * i + a]).abs() < 1e-9 * scale);
        }
    }
}

/// The areas' part of the Jacobian is the derivative of the forces with respect to the node
/// areas at fixed positions (central differences along one direction of area change).
#[test]
fn area_jacobian_matches_finite_differences_of_force() {
    let si = interaction(Periodicity { x: Some(1.6), z: None }, true);
    let (pts, areas, ids) = random_cells(5, 20);
    let jac = si.jacobian(&Surface::new(&pts, &areas, &ids)).unwrap();
    let da: Vec<f64> = (0..pts.len()).map(|i| areas[i] * (0.7 * i as f64).sin()).collect();
    let y = jac.apply_areas(&da).unwrap();
    let h = 1e-6;
    let at = |s: f64| {
        let a: Vec<f64> = areas.iter().zip(&da).map(|(a, d)| a + s * d).collect();
        si.compute(&Surface::new(&pts, &a, &ids)).unwrap().forces
    };
    let (fp, fm) = (at(h), at(-h));
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for i in 0..pts.len() {
        for a in 0..3 {
            worst = worst.max(((fp[i][a] - fm[i][a]) / (2.0 * h) - y[i][a]).abs());
            scale = scale.max(y[i][a].abs());
        }
    }
    assert!(scale > 0.0);
    assert!(worst < 1e-6 * scale, "worst {worst}, scale {scale}");
    assert!(jac.apply_areas(&da[1..]).is_err());
}

#[test]
fn parallel_equals_serial() {
    let (pts, areas, ids) = random_cells(19, 200);
    let s = interaction(Periodicity { x: Some(2.0), z: Some(2.0) }, false);
    let p = interaction(Periodicity { x: Some(2.0), z: Some(2.0) }, true);
    let surf = Surface::new(&pts, &areas, &ids);
    assert_eq!(s.compute(&surf).unwrap(), p.compute(&surf).unwrap());
    assert_eq!(s.jacobian(&surf).unwrap(), p.jacobian(&surf).unwrap());
}

#[test]
fn bad_input_gives_named_errors() {
    let si = interaction(Periodicity::none(), true);
    let pts = [[0.0, 0.0, 0.0], [0.0, 0.2, 0.0]];
    let ids = [0, 1];
    let e = si.compute(&Surface::new(&pts, &[0.01, 0.0], &ids)).unwrap_err();
    assert_eq!(e, AggregationError::NonPositiveEntry { field: "areas", index: 1, value: 0.0 });
    let nan = [[0.0, f64::NAN, 0.0], [0.0, 0.2, 0.0]];
    assert!(matches!(
        si.compute(&Surface::new(&nan, &[0.01, 0.01], &ids)),
        Err(AggregationError::NonFiniteEntry { field: "points", index: 0, .. })
    ));
    assert!(matches!(
        si.compute(&Surface::new(&pts, &[0.01], &ids)),
        Err(AggregationError::LengthMismatch { field: "areas", .. })
    ));
    let same = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    assert!(matches!(
        si.compute(&Surface::new(&same, &[0.01, 0.01], &ids)),
        Err(AggregationError::CoincidentNodes { .. })
    ));
    let huge = [[-1e308, 0.0, 0.0], [1e308, 0.2, 0.0]];
    assert!(matches!(
        si.compute(&Surface::new(&huge, &[0.01, 0.01], &ids)),
        Err(AggregationError::NotFinite { .. })
    ));
    let normals = [[0.0, 1.0, 0.0]];
    let s = Surface { points: &pts, areas: &[0.01, 0.01], cell_ids: &ids, normals: Some(&normals) };
    assert!(matches!(si.compute(&s), Err(AggregationError::LengthMismatch { field: "normals", .. })));
    let m = cg();
    let tiny_box = SurfaceForceOptions {
        cutoff: 0.5,
        periodicity: Periodicity { x: Some(0.8), z: None },
        parallel: true,
    };
    assert!(matches!(
        SurfaceInteraction::new(m, tiny_box),
        Err(AggregationError::CutoffTooLargeForBox { axis: 'x', .. })
    ));
    assert!(matches!(
        SurfaceInteraction::new(m, SurfaceForceOptions { cutoff: -1.0, ..Default::default() }),
        Err(AggregationError::NotPositive { field: "cutoff", .. })
    ));
}

#[test]
fn normal_tractions_and_same_cell_exclusion() {
    let si = interaction(Periodicity::none(), true);
    let m = cg();
    let pts = [[0.0, 0.0, 0.0], [0.0, m.r0 * 1.5, 0.0], [0.0, m.r0 * 0.5, 0.0]];
    let ids = [0, 1, 0];
    let normals = [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    let areas = [0.01, 0.01, 0.01];
    let out = si
        .compute(&Surface { points: &pts, areas: &areas, cell_ids: &ids, normals: Some(&normals) })
        .unwrap();
    assert_eq!(out.n_pairs, 2); // (0,1) and (2,1); (0,2) are the same cell
    let nt = out.normal_tractions.unwrap();
    for i in 0..3 {
        assert!((nt[i] - out.tractions[i][1] * normals[i][1]).abs() < 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn cell_list_equals_brute_force(
        seed in 1u64..u64::MAX,
        n in 0usize..300,
        cutoff in 0.05f64..1.0,
        px in proptest::bool::ANY,
        pz in proptest::bool::ANY,
        spread in 0.5f64..6.0,
    ) {
        let mut rng = Rng(seed);
        let pts: Vec<[f64; 3]> = (0..n).map(|_| [spread * (2.0 * rng.next() - 0.5), spread * rng.next(), spread * (3.0 * rng.next() - 1.0)]).collect();
        let l = 2.0 * cutoff + spread;
        let per = Periodicity { x: px.then_some(l), z: pz.then_some(l) };
        let a = pairs_within(&pts, cutoff, &per).unwrap();
        let b = pairs_within_brute_force(&pts, cutoff, &per).unwrap();
        prop_assert_eq!(a, b);
    }
}
