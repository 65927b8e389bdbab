//! Validation cases of the cell side: RK reproducing conditions, the Morse fit against the full
//! Neu–Meiselman model, and Einstein's viscosity of a dilute suspension of rigid spheres through
//! the whole coupled step.

use anyhow::Result;
use ifem_aggregation::{FitOptions, fit_morse_to, presets};
use ifem_core::output::plot;
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::SolverOptions;
use ifem_rkpm::kernel::{Kernel, Support};
use ifem_rkpm::shape::{Basis, RkApproximation};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::Case;

/// Deterministic jitter in [−0.5, 0.5).
fn jitter(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
    (*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// RK shape functions on a jittered cloud reproduce 1, x, y, z and their gradients (paper
/// eqs. 12–13; the reproducing conditions Σ N_I p(x_I) = p(x), Σ ∇N_I p(x_I) = ∇p(x)).
pub fn rk_reproducing() -> Result<Vec<Case>> {
    let (n, h) = (7usize, 0.5);
    let mut s = 0x1234_5678_9abc_def0;
    let mut nodes = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = [i, j, k].map(|a| a as f64 * h);
                nodes.push(Point3::new(
                    p[0] + 0.3 * h * jitter(&mut s),
                    p[1] + 0.3 * h * jitter(&mut s),
                    p[2] + 0.3 * h * jitter(&mut s),
                ));
            }
        }
    }
    let supports = vec![Support::isotropic(2.2 * h)?; nodes.len()];
    let rk = RkApproximation::new(nodes.clone(), supports, Kernel::CubicSpline, Basis::Linear)?;
    let (mut value_err, mut grad_err) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let x = Point3::new(
            (1.0 + 4.0 * (jitter(&mut s) + 0.5)) * h,
            (1.0 + 4.0 * (jitter(&mut s) + 0.5)) * h,
            (1.0 + 4.0 * (jitter(&mut s) + 0.5)) * h,
        );
        let shape = rk.evaluate(&x)?;
        // p = 1 and p = x_d
        let mut sum = 0.0;
        let mut grad_sum = Vector3::zeros();
        let mut first = Vector3::zeros();
        let mut grad_first = nalgebra::Matrix3::zeros();
        for ((&i, &w), g) in shape.indices.iter().zip(&shape.values).zip(&shape.gradients) {
            sum += w;
            grad_sum += g;
            first += nodes[i].coords * w;
            grad_first += nodes[i].coords * g.transpose();
        }
        value_err = value_err.max((sum - 1.0).abs()).max((first - x.coords).amax() / (6.0 * h));
        grad_err = grad_err.max(grad_sum.amax() * h).max((grad_first - nalgebra::Matrix3::identity()).amax());
    }
    Ok(vec![
        Case {
            name: "RK reproducing conditions, jittered 7³ cloud".into(),
            quantity: "max |Σ N_I p(x_I) − p(x)|, p ∈ {1, x, y, z} (x scaled by the cloud size)".into(),
            reference: "0 (exact for a linear basis)".into(),
            measured: value_err,
            tolerance: "≤ 1e-12".into(),
            pass: value_err <= 1e-12,
            detail: "200 random points, cubic spline, support 2.2 spacings, ±15 % jitter".into(),
        },
        Case {
            name: "RK gradient reproducing conditions".into(),
            quantity: "max |Σ ∇N_I p(x_I) − ∇p(x)| (dimensionless)".into(),
            reference: "0".into(),
            measured: grad_err,
            tolerance: "≤ 1e-10".into(),
            pass: grad_err <= 1e-10,
            detail: "same points; Σ∇N_I = 0 and Σ ∇N_I x_Iᵀ = I".into(),
        },
    ])
}

/// The Morse potential fitted to the full depletion + electrostatic model (paper eqs. 5–10,
/// Fig. 1) keeps its well: depth and position against the full model's minimum.
pub fn morse_fit() -> Result<Vec<Case>> {
    let nm = presets::dextran_70_model(1.0, 1.0)?;
    // the full model's minimum on a fine grid (µJ/m², nm)
    let (mut d_min, mut e_min) = (0.0, f64::INFINITY);
    for k in 0..=19_000 {
        let d = 11.0 + 0.001 * k as f64;
        let e = nm.total_energy(d);
        if e < e_min {
            (d_min, e_min) = (d, e);
        }
    }
    let fit = fit_morse_to(&nm, 0.011, 0.030, 161, FitOptions::default())?;
    let (de, beta, r0) = fit.morse.paper_units();
    let depth_err = de / -e_min - 1.0;
    Ok(vec![
        Case {
            name: "Morse fit to Neu–Meiselman, dextran 70 1 g/dL".into(),
            quantity: "well depth De (µJ/m²)".into(),
            reference: format!("full model's minimum {:.4}", -e_min),
            measured: de,
            tolerance: "relative 10 %".into(),
            pass: depth_err.abs() < 0.10 && fit.converged,
            detail: format!(
                "relative difference {depth_err:+.2e}; β = {beta:.4} 1/nm, rms residual {:.2e} µJ/m² ({:.1} % of the depth: three Morse parameters cannot follow the electrostatic tail, so the least-squares well is that much off), fit over 11–30 nm (paper's printed set: De = 4.1, β = 0.39, r0 = 13)",
                fit.rms_residual,
                100.0 * fit.rms_residual / -e_min
            ),
        },
        Case {
            name: "Morse fit to Neu–Meiselman, well position".into(),
            quantity: "r0 (nm)".into(),
            reference: format!("full model's minimum at {d_min:.3} nm"),
            measured: r0,
            tolerance: "± 1 nm".into(),
            pass: (r0 - d_min).abs() < 1.0,
            detail: format!("difference {:+.3} nm", r0 - d_min),
        },
    ])
}

/// One mesh of Einstein's case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EinsteinRow {
    /// Element size (µm).
    pub h_um: f64,
    /// Intrinsic viscosity [µ] = (µ_eff/µ − 1)/φ.
    pub intrinsic: f64,
    /// Volume fraction φ.
    pub haematocrit: f64,
    /// Wall seconds per step.
    pub seconds_per_step: f64,
}

/// Sphere radius and box edge of Einstein's case (µm).
const EINSTEIN_R_UM: f64 = 3.0;
const EINSTEIN_L_UM: f64 = 18.0;

/// How Einstein's sphere is held rigid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Holding {
    /// The scene's default: every particle tied to the rigid motion (penalty, refactored).
    Tie,
    /// `stiffening_form = "rigid-cells"`: no slip at markers one element apart, the operator
    /// factored once.
    Markers,
}

/// One rigid sphere in the middle of a sheared periodic box: the intrinsic viscosity
/// [µ] = (µ_eff/µ − 1)/φ on uniform meshes (one row each).
pub fn einstein_measure(quick: bool, holding: Holding) -> Result<Vec<EinsteinRow>> {
    let meshes: &[usize] = if quick { &[12, 18] } else { &[12, 18, 24] };
    let (r, l) = (EINSTEIN_R_UM, EINSTEIN_L_UM);
    let mut rows = Vec::new();
    for &n in meshes {
        let text = format!(
            "title = \"Einstein: one rigid sphere\"\n\
             [domain]\nsize_um = [{l}, {l}, {l}]\nelements = [{n}, {n}, {n}]\nband_ratio = 1.0\n\
             [flow]\nshear_rate_per_s = 1.0\n\
             [time]\ndt_s = 0.01\nend_s = 0.01\n{form}\
             [cells]\nshape = \"sphere\"\nradius_um = {r}\nstiffness = \"hardened\"\n\
             [[cells.place]]\ncenter_um = [{}, 0.0, 0.0]\n",
            l / 2.0,
            form = match holding {
                Holding::Tie => "",
                Holding::Markers => "stiffening_form = \"rigid-cells\"\n",
            }
        );
        let scene = Scene::from_toml(&text)?;
        let mut run = Run::new(scene, None, &SolverOptions::default())?;
        while !run.finished() {
            run.step()?;
        }
        let s = run.finish()?;
        let intrinsic = (s.mu_relative - 1.0) / s.haematocrit;
        rows.push(EinsteinRow {
            h_um: l / n as f64,
            intrinsic,
            haematocrit: s.haematocrit,
            seconds_per_step: s.seconds_per_step,
        });
        eprintln!("  Einstein ({holding:?}) {n}³: h = {:.3} µm, [µ] = {intrinsic:.4}", l / n as f64);
    }
    Ok(rows)
}

/// The least-squares line of [µ]^{1/3} against h: (intercept, slope).
///
/// The immersed sphere's hydrodynamic radius is r + c h (the transfer kernel's width); with
/// [µ] = [µ]₀ (r_eff/r)³ the cube root of [µ] is linear in h, and its intercept cubed is [µ]₀.
pub fn einstein_fit(rows: &[EinsteinRow]) -> (f64, f64) {
    let m = rows.len() as f64;
    let (sx, sy) = rows.iter().fold((0.0, 0.0), |(a, b), r| (a + r.h_um, b + r.intrinsic.cbrt()));
    let (mx, my) = (sx / m, sy / m);
    let sxy: f64 = rows.iter().map(|r| (r.h_um - mx) * (r.intrinsic.cbrt() - my)).sum();
    let sxx: f64 = rows.iter().map(|r| (r.h_um - mx).powi(2)).sum();
    let slope = sxy / sxx;
    (my - slope * mx, slope)
}

/// Einstein's case from its rows: the h → 0 limit of [µ] against 2.5 (paper eq. 21). The single
/// sphere sees its periodic images (φ = 1.9 %) and the walls (H = 6r), which raise [µ] by a few
/// per cent (Batchelor & Green's 2.5 + 6.2φ gives 2.62 at this φ): hence the 10 % tolerance.
pub fn einstein_case(rows: &[EinsteinRow], holding: Holding) -> Case {
    let r = EINSTEIN_R_UM;
    let (cube_root_limit, _) = einstein_fit(rows);
    let limit = cube_root_limit.powi(3);
    // effective radius excess per element size on each mesh
    let excess: Vec<String> = rows
        .iter()
        .map(|row| format!("{:.2}", r * ((row.intrinsic / limit).cbrt() - 1.0) / row.h_um))
        .collect();
    let table: Vec<String> = rows
        .iter()
        .map(|row| {
            format!("h {:.3} µm: [µ] {:.3} ({:.1} s/step)", row.h_um, row.intrinsic, row.seconds_per_step)
        })
        .collect();
    let err = limit / 2.5 - 1.0;
    let (name, how) = match holding {
        Holding::Tie => {
            ("Einstein, one rigid sphere r = 3 µm in an 18³ µm sheared box (φ = 1.94 %)", "rigid tie")
        }
        Holding::Markers => (
            "Rigid cells at markers (operator factored once): Einstein's sphere r = 3 µm, 18³ µm box (φ = 1.94 %)",
            "rigid cells held at outer-sheet markers one element apart (time.stiffening_form = rigid-cells)",
        ),
    };
    Case {
        name: name.into(),
        quantity: "intrinsic viscosity [µ]₀, h → 0 (cube root linear in h)".into(),
        reference: "2.5 (eq. 21)".into(),
        measured: limit,
        tolerance: "relative 10 % (finite φ, walls)".into(),
        pass: err.abs() < 0.10 && cube_root_limit > 0.0,
        detail: format!(
            "{}; (r_eff − r)/h = [{}]; relative difference {err:+.3}; hardened cells, {how}, parameter set: paper printed stiffness, no aggregation",
            table.join("; "),
            excess.join(", ")
        ),
    }
}

/// The plot of Einstein's case: [µ] on each mesh, the fit used for the extrapolation down to
/// h = 0, and Einstein's 2.5 there.
pub fn einstein_plot(rows: &[EinsteinRow], path: &std::path::Path) -> Result<()> {
    let (a, b) = einstein_fit(rows);
    let h_max = rows.iter().map(|r| r.h_um).fold(0.0, f64::max);
    let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.h_um, r.intrinsic)).collect();
    let fit: Vec<(f64, f64)> = (0..=40)
        .map(|k| {
            let h = h_max * k as f64 / 40.0;
            (h, (a + b * h).powi(3))
        })
        .collect();
    let phi = rows.first().map_or(f64::NAN, |r| r.haematocrit);
    let figure = plot::Figure {
        title: "Einstein: intrinsic viscosity of one rigid sphere against the element size".into(),
        caption: format!(
            "parameter set: paper's printed constants (hardened cells, rigid tie), no aggregation; r = {EINSTEIN_R_UM} µm in an {EINSTEIN_L_UM}³ µm sheared box, φ = {:.2} %",
            100.0 * phi
        ),
        x_label: "element size h (µm)".into(),
        y_label: "[µ] = (µ_eff/µ − 1)/φ (–)".into(),
        series: vec![
            plot::Series::new("ours: one step on each uniform mesh", &points, plot::Style::Markers),
            plot::Series::new(
                format!(
                    "fit used for the extrapolation: [µ]^(1/3) linear in h, [µ]₀ = {:.3} at h = 0",
                    a.powi(3)
                ),
                &fit,
                plot::Style::Dashed,
            ),
            plot::Series::new("Einstein's 2.5 at h = 0 (paper eq. 21)", &[(0.0, 2.5)], plot::Style::Markers),
        ],
        notes: vec![
            "the immersed sphere drags the fluid as if its radius were r + 1.1 h, so [µ] = [µ]₀ (1 + 1.1 h/r)³ falls towards [µ]₀ as the mesh is refined".into(),
            format!(
                "at this φ the periodic images raise [µ] a little: Batchelor & Green's 2.5 + 6.2φ = {:.2}",
                2.5 + 6.2 * phi
            ),
        ],
    };
    plot::figure(path, &figure)?;
    Ok(())
}
