//! Backward Euler of rigid bodies under conservative loads, as a minimizing movement.
//!
//! With a linear resistance `S` (symmetric positive definite, the bodies' hydrodynamic
//! resistance) and a load `f(d) = −∇E(d)` of the bodies' displacement `d = h u` over a step of
//! length `h`, the implicit step `S u + g = f(h u)` is the stationarity condition of
//!
//! ```text
//! Φ(u) = ½ uᵀ S u + gᵀ u + E(h u) / h
//! ```
//!
//! (Jordan–Kinderlehrer–Otto's minimizing movement; `g` the bodies' part of the flow without
//! loads). `Φ` is bounded below whenever `E` is, so the step has a solution at any `h`, and
//! `Φ(u) ≤ Φ(0)`: without flow (`g = 0`) the energy cannot grow through a step. Newton with a line search on `Φ` descends to a minimum
//! (a local one: `E` is not convex). Beyond the inflection point of an attraction the Hessian
//! `S + h K` (`K = ∇²E`) may be indefinite far from the minimum: there the direction uses
//! `S + h K₊`, `K₊` the positive part, a descent direction of `Φ` whatever `h`. A step Newton
//! does not finish in a few tens of iterations is split into sub-steps ([`advance`]). Used by [`super::constraint`] for rigid cells
//! whose aggregation and tethers are taken at the end of the step (issue 14, item 5).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Most Newton iterations of one step.
pub const MAX_NEWTON: usize = 60;

/// The loads at one trial: energy `E`, force `f = −∇E` and, when asked, stiffness `K = ∇²E`
/// (any asymmetry is dropped).
pub struct Loads {
    pub energy: f64,
    pub force: DVector<f64>,
    pub stiffness: Option<DMatrix<f64>>,
}

/// The converged step: the velocity `u`, the loads (their force averaged over the sub-steps,
/// their energy and stiffness at the end), the Newton iterations and the sub-steps taken.
pub struct Movement {
    pub u: DVector<f64>,
    pub loads: Loads,
    pub iterations: usize,
    pub substeps: usize,
}

/// Why a step found no minimum.
#[derive(Debug, Clone, PartialEq)]
pub enum NoMovement {
    /// Not converged to `tol` in [`MAX_NEWTON`] iterations; the relative gradient left.
    Unconverged(f64),
    /// The loads are not finite at the trial the line search reached.
    NonFinite,
}

/// `J_l(θ)ᵀ T`: the torque `T` on a body turned by the rotation vector `θ` (`R = exp([θ]×)`)
/// as the negative gradient of its energy with respect to `θ` (`δR Rᵀ = [J_l(θ) δθ]×`, `J_l`
/// the left Jacobian of SO(3)). Backward Euler on the rotation vector balances this, not `T`:
/// the two differ by `O(|θ|) T`, and only this one makes the step the stationary point of `Φ`.
pub fn rotation_gradient(theta: Vector3<f64>, torque: Vector3<f64>) -> Vector3<f64> {
    let a = theta.norm();
    let (c1, c2) = if a < 1e-4 {
        (0.5 - a * a / 24.0, 1.0 / 6.0 - a * a / 120.0)
    } else {
        ((1.0 - a.cos()) / (a * a), (a - a.sin()) / (a * a * a))
    };
    let k = theta.cross_matrix();
    let jl = Matrix3::identity() + k * c1 + k * k * c2;
    jl.transpose() * torque
}

/// The positive semi-definite part of the symmetric part of `k`.
pub fn positive_part(k: &DMatrix<f64>) -> DMatrix<f64> {
    let sym = (k + k.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let clipped = DMatrix::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0)));
    &eig.eigenvectors * clipped * eig.eigenvectors.transpose()
}

/// Minimizes `Φ(v) = ½ vᵀ S v + gᵀ v + E(d₀ + τ v) / τ` over the velocity `v` of a step of
/// length `tau` from the displacement `d0`, from rest, to relative gradient `tol` (against the
/// largest of `|S v|`, `|g|`, `|f|` at the start and now); `loads(d, stiffness)` evaluates the
/// loads at displacement `d`, with the stiffness when `stiffness` is true. At most `max_newton`
/// iterations.
fn minimize<E>(
    (s, g): (&DMatrix<f64>, &DVector<f64>),
    (tau, d0): (f64, &DVector<f64>),
    (tol, max_newton): (f64, usize),
    loads: &mut impl FnMut(&DVector<f64>, bool) -> Result<Loads, E>,
) -> Result<Result<Movement, NoMovement>, E> {
    let phi = |v: &DVector<f64>, l: &Loads| 0.5 * v.dot(&(s * v)) + g.dot(v) + l.energy / tau;
    let mut v = DVector::zeros(s.nrows());
    let mut at = loads(d0, true)?;
    // the gradient is measured against the loads and the drag at the start and now (at the
    // bottom of a well both of the latter vanish)
    let reference = g.norm().max(at.force.norm());
    let mut left = f64::INFINITY;
    for iterations in 0..max_newton {
        if !at.energy.is_finite() || at.force.iter().any(|x| !x.is_finite()) {
            return Ok(Err(NoMovement::NonFinite));
        }
        let sv = s * &v;
        let grad = &sv + g - &at.force;
        let scale = sv.norm().max(at.force.norm()).max(reference).max(f64::MIN_POSITIVE);
        left = grad.norm() / scale;
        if left <= tol {
            if at.stiffness.is_none() {
                at = loads(&(d0 + &v * tau), true)?;
            }
            return Ok(Ok(Movement { u: v, loads: at, iterations, substeps: 1 }));
        }
        let k = match at.stiffness.take() {
            Some(k) => k,
            None => loads(&(d0 + &v * tau), true)?
                .stiffness
                .unwrap_or_else(|| DMatrix::zeros(s.nrows(), s.ncols())),
        };
        let sym = (&k + k.transpose()) * (0.5 * tau);
        let newton = (s + &sym).cholesky().map(|c| c.solve(&-&grad));
        let dir = match newton {
            Some(p) if p.dot(&grad) < 0.0 => p,
            _ => match (s + positive_part(&sym)).cholesky() {
                Some(c) => c.solve(&-&grad),
                None => return Ok(Err(NoMovement::NonFinite)),
            },
        };
        // backtracking on Φ (Armijo). Near the minimum Φ's decrease sinks below its rounding:
        // there a step that halves the gradient without raising Φ beyond that rounding is taken
        let (phi0, slope) = (phi(&v, &at), grad.dot(&dir));
        let rounding = 1e-12 * (0.5 * v.dot(&sv).abs() + g.dot(&v).abs() + (at.energy / tau).abs());
        let mut alpha = 1.0;
        let next = loop {
            let trial = &v + &dir * alpha;
            let l = loads(&(d0 + &trial * tau), false)?;
            let phi1 = phi(&trial, &l);
            let armijo = phi1 <= phi0 + 1e-4 * alpha * slope;
            let closer = phi1 <= phi0 + rounding && (s * &trial + g - &l.force).norm() <= 0.5 * grad.norm();
            let ok = l.energy.is_finite() && (armijo || closer);
            if ok || alpha < 1e-6 {
                break (trial, l);
            }
            alpha *= 0.5;
        };
        (v, at) = next;
    }
    Ok(Err(NoMovement::Unconverged(left)))
}

/// Newton iterations a sub-step may take before the step is split further.
const SPLIT_AFTER: usize = 25;

/// Most sub-steps a step is split into.
pub const MAX_SPLIT: usize = 64;

/// The bodies' implicit step of length `h` (module doc) with the resistance `s` and the flow's
/// part `g` held over it: the velocity `u` with `S u + g = f̄`, `f̄` the loads averaged over the
/// sub-steps (one, or as many as it takes for Newton to converge: a large step across a curved
/// valley of `E` — one cell rolling on another in an attraction well narrower than its path's
/// sag — is split into backward Euler sub-steps, each from where the last ended), the
/// stiffness at the end, and the Newton iterations and sub-steps taken. `loads(d, stiffness)`
/// evaluates the loads at the bodies' displacement `d` from the step's start.
pub fn advance<E>(
    s: &DMatrix<f64>,
    g: &DVector<f64>,
    h: f64,
    tol: f64,
    mut loads: impl FnMut(&DVector<f64>, bool) -> Result<Loads, E>,
) -> Result<Result<Movement, NoMovement>, E> {
    let mut parts = 1;
    loop {
        let tau = h / parts as f64;
        let last = parts == MAX_SPLIT;
        let max_newton = if last { MAX_NEWTON } else { SPLIT_AFTER };
        let mut d = DVector::zeros(s.nrows());
        let mut mean = DVector::zeros(s.nrows());
        let (mut iterations, mut end) = (0, None);
        for _ in 0..parts {
            match minimize((s, g), (tau, &d), (tol, max_newton), &mut loads)? {
                Ok(m) => {
                    d += &m.u * tau;
                    mean += &m.loads.force / parts as f64;
                    iterations += m.iterations;
                    end = Some(m.loads);
                }
                Err(e) if last => return Ok(Err(e)),
                Err(_) => {
                    end = None;
                    break;
                }
            }
        }
        if let Some(at) = end {
            let loads = Loads { force: mean, ..at };
            return Ok(Ok(Movement { u: d / h, loads, iterations, substeps: parts }));
        }
        parts *= 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body on a Morse well `E(x) = D (1 − e^{−β(x−r0)})² − D`, resistance `s`, no flow:
    /// backward Euler is `s (x − x0)/h = −E'(x)`, solved here by bisection.
    fn morse(x: f64) -> (f64, f64, f64) {
        let (d, beta, r0) = (100.0, 3.0, 1.0);
        let e = (-beta * (x - r0)).exp();
        (
            d * (1.0 - e).powi(2) - d,
            -2.0 * d * beta * e * (1.0 - e),
            2.0 * d * beta * beta * e * (2.0 * e - 1.0),
        )
    }

    fn solve(x0: f64, s: f64, h: f64) -> (f64, usize) {
        let sm = DMatrix::from_element(1, 1, s);
        let g = DVector::zeros(1);
        let m = advance::<()>(&sm, &g, h, 1e-10, |d, stiff| {
            let (e, f, k) = morse(x0 + d[0]);
            Ok(Loads {
                energy: e,
                force: DVector::from_element(1, f),
                stiffness: stiff.then(|| DMatrix::from_element(1, 1, k)),
            })
        })
        .unwrap()
        .unwrap();
        (x0 + h * m.u[0], m.iterations)
    }

    #[test]
    fn a_body_beyond_the_inflection_falls_into_the_well_at_any_step() {
        // started at 2.0 (beyond the inflection at r0 + ln2/β ≈ 1.23): explicit Euler with
        // h/s = 1 would jump to x = 2 + 2Dβe^{-3}(1 − e^{-3})·… far past the well; the
        // minimizing movement lands between the start and the minimum, and at a huge step on it
        for (h, lands) in [(1e-3, None), (1.0, None), (1e4, Some(1.0))] {
            let (x, its) = solve(2.0, 1.0, h);
            let (_, f, _) = morse(x);
            // the backward Euler equation holds
            assert!((1.0 * (x - 2.0) / h - f).abs() < 1e-8 * (1.0 + f.abs()), "h {h}: x {x}");
            assert!(x < 2.0 && x > 1.0 - 1e-6, "h {h}: x {x} left the well");
            if let Some(r0) = lands {
                assert!((x - r0).abs() < 1e-3, "h {h}: x {x} not at the minimum");
            }
            assert!(its < 30, "h {h}: {its} Newton iterations");
        }
    }

    #[test]
    fn the_rotation_gradient_is_the_derivative_of_the_energy_of_a_turned_body() {
        // a body with arm r under a constant force f: E(θ) = −f·(exp([θ]×) r)
        let (r, f) = (Vector3::new(1.0, -0.5, 2.0), Vector3::new(0.3, 1.0, -0.7));
        let energy = |t: Vector3<f64>| -f.dot(&(nalgebra::Rotation3::new(t) * r));
        for theta in [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.3, -0.2, 0.5), Vector3::new(1.5, 0.4, -0.9)]
        {
            let torque = (nalgebra::Rotation3::new(theta) * r).cross(&f);
            let grad = rotation_gradient(theta, torque);
            for a in 0..3 {
                let mut e = Vector3::zeros();
                e[a] = 1e-6;
                let fd = -(energy(theta + e) - energy(theta - e)) / 2e-6;
                assert!((fd - grad[a]).abs() < 1e-7, "θ {theta:?} axis {a}: {fd} vs {}", grad[a]);
            }
        }
    }

    #[test]
    fn an_indefinite_start_still_descends() {
        // far beyond the inflection the stiffness is negative and larger than s/h
        let (_, _, k) = morse(1.6);
        assert!(k < 0.0);
        let h = 10.0 / k.abs();
        let (x, _) = solve(1.6, 1.0, h);
        let (_, f, _) = morse(x);
        assert!(((x - 1.6) / h - f).abs() < 1e-6 * (1.0 + f.abs()) && x < 1.6, "x {x}");
    }
}
