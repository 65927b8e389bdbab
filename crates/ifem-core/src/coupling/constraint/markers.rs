//! Where a rigid cell is held: its markers, outer-sheet particles about one element apart.

use nalgebra::{Point3, Vector3};

use ifem_fluid::Mesh;

use crate::transfer::node_extents;

/// The markers of a cell: outer-sheet particles (sheet 0 of the membrane, indices `0..n_surface`
/// of `x`) kept greedily in index order when at least `spacing` from every one kept, in the metric
/// `|Δx|_h = (Σ_a (Δx_a / h_a)²)^{1/2}` of the element extents `h` (µm per axis): markers about
/// `spacing` elements apart along every axis of an anisotropic mesh.
pub fn select_markers(x: &[Point3<f64>], n_surface: usize, h: Vector3<f64>, spacing: f64) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::new();
    for i in 0..n_surface.min(x.len()) {
        if kept.iter().all(|&j| (x[i] - x[j]).component_div(&h).norm() >= spacing) {
            kept.push(i);
        }
    }
    kept
}

/// The median per axis, over the mesh nodes within `radius` of `centre`, of the extents of the
/// elements around each (µm): the grid spacing a cell there sees.
pub(super) fn extents_near(mesh: &Mesh, centre: Point3<f64>, radius: f64) -> Vector3<f64> {
    let all = node_extents(mesh);
    let near: Vec<_> = all
        .iter()
        .zip(&mesh.nodes)
        .filter(|(_, x)| (Point3::from(**x) - centre).norm() <= radius)
        .map(|(e, _)| *e)
        .collect();
    let pick = if near.is_empty() { &all } else { &near };
    Vector3::from_fn(|a, _| {
        let mut v: Vec<f64> = pick.iter().map(|e| e[a]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    })
}
