//! The region a cell's closed outer surface encloses, seen by the fluid mesh: the part `φ_e` of
//! each element inside it, for the cytoplasm's viscosity ([`ifem_fluid::StokesFlow::set_viscosity_contrast`]).
//!
//! A point is inside where the winding number of the surface about it is not zero: 1 inside and
//! 0 outside for any closed surface, however deformed. [`winding_number`] sums its triangles'
//! solid angles over 4π (Van Oosterom & Strackee 1983), every triangle for every point;
//! [`Enclosure`] counts the signed crossings of a ray along +z instead, from the few triangles
//! binned under the point, the same integer at a cost independent of the surface's size (on the
//! modes case's 3000-particle cell and 24 × 50 × 12 elements: 4 s a step by solid angles). `φ_e`
//! is the share of 27 points (a 3 × 3 × 3 grid of the reference cube; a tetrahedron's
//! quadrature points) that are inside. An element farther from the surface than its own size is
//! wholly in or out, judged at its centre.

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use ifem_fluid::Mesh;
use ifem_fluid::element::ElementKind;

/// Winding number of the closed triangulated surface (`vertices`, outward `triangles`) about
/// `p`: 1 inside, 0 outside.
pub fn winding_number(vertices: &[Point3<f64>], triangles: &[[usize; 3]], p: &Point3<f64>) -> f64 {
    let omega: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i] - p);
            let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
            let num = a.dot(&b.cross(&c));
            let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
            2.0 * num.atan2(den)
        })
        .sum();
    omega / (4.0 * std::f64::consts::PI)
}

/// A closed triangulated surface (outward triangles) prepared for inside tests: its triangles
/// binned by their extent in the x–y plane.
pub struct Enclosure<'a> {
    vertices: &'a [Point3<f64>],
    triangles: &'a [[usize; 3]],
    /// The bins' grid: lower corner, bin size (µm) and bins along x and y.
    lo: [f64; 2],
    bin: f64,
    dims: [usize; 2],
    /// Triangles of bin `i`: `items[starts[i]..starts[i + 1]]`.
    starts: Vec<usize>,
    items: Vec<usize>,
}

impl<'a> Enclosure<'a> {
    /// Bins `triangles` of `vertices`, about one edge length to a bin.
    pub fn new(vertices: &'a [Point3<f64>], triangles: &'a [[usize; 3]]) -> Self {
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for v in vertices {
            for d in 0..2 {
                lo[d] = lo[d].min(v[d]);
                hi[d] = hi[d].max(v[d]);
            }
        }
        // at least 1e-9 µm, so that a degenerate (flat) surface still gets one finite bin
        let spread = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
        let bin = (spread / (triangles.len() as f64).sqrt().max(1.0)).max(spread * 1e-3);
        let dims = [0, 1].map(|d| ((hi[d] - lo[d]) / bin) as usize + 1);
        let range = |t: &[usize; 3], d: usize| {
            let (a, b) = t
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &i| (a.min(vertices[i][d]), b.max(vertices[i][d])));
            (((a - lo[d]) / bin) as usize, (((b - lo[d]) / bin) as usize).min(dims[d] - 1))
        };
        let mut counts = vec![0usize; dims[0] * dims[1] + 1];
        let each = |f: &mut dyn FnMut(usize, usize)| {
            for (k, t) in triangles.iter().enumerate() {
                let ((x0, x1), (y0, y1)) = (range(t, 0), range(t, 1));
                for i in x0..=x1 {
                    for j in y0..=y1 {
                        f(i * dims[1] + j, k);
                    }
                }
            }
        };
        each(&mut |b, _| counts[b + 1] += 1);
        for b in 0..dims[0] * dims[1] {
            counts[b + 1] += counts[b];
        }
        let mut items = vec![0; counts[dims[0] * dims[1]]];
        let mut next = counts.clone();
        each(&mut |b, k| {
            items[next[b]] = k;
            next[b] += 1;
        });
        Self { vertices, triangles, lo, bin, dims, starts: counts, items }
    }

    /// The winding number of the surface about `p`: the crossings of the ray from `p` along +z,
    /// +1 where it leaves through a triangle facing up, −1 where it enters through one facing
    /// down. A ray through an edge or a vertex in projection is decided as if `p` were moved
    /// by (ε, ε²) in x–y, the same way for every triangle that shares it, so it is counted once.
    pub fn winding(&self, p: &Point3<f64>) -> i32 {
        let cell = [0, 1].map(|d| (p[d] - self.lo[d]) / self.bin);
        if (0..2).any(|d| !(cell[d] >= 0.0 && cell[d] < self.dims[d] as f64)) {
            return 0;
        }
        let b = cell[0] as usize * self.dims[1] + cell[1] as usize;
        self.items[self.starts[b]..self.starts[b + 1]]
            .iter()
            .map(|&k| self.crossing(self.triangles[k], p))
            .sum()
    }

    /// ±1 if the ray from `p` along +z crosses triangle `t` facing up or down, else 0.
    fn crossing(&self, t: [usize; 3], p: &Point3<f64>) -> i32 {
        let [s0, s1, s2] = [(t[1], t[2]), (t[2], t[0]), (t[0], t[1])].map(|(a, b)| self.side(a, b, p));
        if s0.signum() != s1.signum() || s1.signum() != s2.signum() {
            return 0;
        }
        // barycentric weights of p's projection (the orientations are those of the sub-triangles)
        let z = (s0.abs() * self.vertices[t[0]].z
            + s1.abs() * self.vertices[t[1]].z
            + s2.abs() * self.vertices[t[2]].z)
            / (s0.abs() + s1.abs() + s2.abs());
        if z > p.z { s0.signum() as i32 } else { 0 }
    }

    /// The orientation of `p` against the directed edge a → b in x–y, never zero: computed on
    /// the edge ordered by vertex index (so both triangles of an edge see the same number), a tie
    /// broken by the perturbation (ε, ε²) of `p`.
    fn side(&self, a: usize, b: usize, p: &Point3<f64>) -> f64 {
        let (sign, (a, b)) = if a < b { (1.0, (a, b)) } else { (-1.0, (b, a)) };
        let (a, b) = (&self.vertices[a], &self.vertices[b]);
        let o = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
        let tie = if b.y != a.y { -(b.y - a.y) } else { b.x - a.x };
        let s = if o != 0.0 { o } else { f64::MIN_POSITIVE.copysign(tie) };
        sign * s
    }
}

/// Reference points of an element's inside test.
fn samples(kind: ElementKind) -> Vec<[f64; 3]> {
    match kind {
        ElementKind::Hex8 => {
            let s = |i: usize| 2.0 * (i as f64) / 3.0 - 2.0 / 3.0;
            (0..27).map(|k| [s(k / 9), s(k / 3 % 3), s(k % 3)]).collect()
        }
        ElementKind::Tet4 => kind.quadrature().iter().map(|(xi, _)| *xi).collect(),
    }
}

/// Every element with a part inside the surface, with that part `φ_e ∈ (0, 1]`. `image` maps a
/// point to its periodic image nearest the cell (the identity without periodic axes), so that
/// a cell across a periodic face marks the elements on both sides.
pub fn element_fractions(
    mesh: &Mesh,
    vertices: &[Point3<f64>],
    triangles: &[[usize; 3]],
    image: impl Fn(Point3<f64>) -> Point3<f64> + Sync,
) -> Vec<(usize, f64)> {
    let (lo, hi) = vertices.iter().fold((vertices[0], vertices[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let edge = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (vertices[a] - vertices[b]).norm())
        .fold(0.0f64, f64::max);
    let (kind, nn) = (mesh.kind, mesh.kind.n_nodes());
    let refs = samples(kind);
    let enclosure = Enclosure::new(vertices, triangles);
    let mut n = [0.0; 8];
    let weights: Vec<[f64; 8]> = refs
        .iter()
        .map(|xi| {
            kind.shape(*xi, &mut n);
            n
        })
        .collect();
    (0..mesh.n_elements())
        .into_par_iter()
        .filter_map(|e| {
            let corners: Vec<Point3<f64>> =
                mesh.element(e).iter().map(|&k| Point3::from(mesh.nodes[k])).collect();
            let centre = Point3::from(corners.iter().map(|p| p.coords).sum::<Vector3<f64>>() / nn as f64);
            let moved = image(centre);
            let shift = moved - centre;
            let size = corners.iter().map(|p| (p - centre).norm()).fold(0.0f64, f64::max);
            if (0..3).any(|d| moved[d] + size < lo[d] || moved[d] - size > hi[d]) {
                return None;
            }
            let near = vertices.iter().map(|v| (v - moved).norm()).fold(f64::MAX, f64::min);
            let inside = |p: &Point3<f64>| enclosure.winding(p) != 0;
            let phi = if near > size + edge {
                if inside(&moved) { 1.0 } else { 0.0 }
            } else {
                let points = weights.iter().map(|w| {
                    let x: Vector3<f64> = corners.iter().zip(w).map(|(p, n)| p.coords * *n).sum();
                    Point3::from(x + shift)
                });
                points.filter(|p| inside(p)).count() as f64 / refs.len() as f64
            };
            (phi > 0.0).then_some((e, phi))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ifem_fluid::BoxMesh;
    use ifem_rkpm::cell::SurfaceMesh;

    /// A sphere of radius `r` as a closed triangulated surface.
    fn sphere(r: f64, center: Point3<f64>) -> (Vec<Point3<f64>>, Vec<[usize; 3]>) {
        let shape = ifem_rkpm::cell::EvansFung::sphere(r).unwrap();
        let s = SurfaceMesh::evans_fung(&shape, 800).unwrap();
        (s.vertices.iter().map(|v| center + v.coords).collect(), s.triangles)
    }

    #[test]
    fn the_fractions_of_a_sphere_sum_to_its_volume_and_follow_its_periodic_image() {
        let (l, n) = ([16.0, 12.0, 12.0], [32, 24, 24]);
        let mesh = BoxMesh::centered(l, n).unwrap().build();
        let h3 = (l[0] / n[0] as f64).powi(3);
        let volume = |f: &[(usize, f64)]| f.iter().map(|(_, p)| p).sum::<f64>() * h3;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 27.0;
        let (v, t) = sphere(3.0, Point3::new(8.0, 0.0, 0.0));
        let inner = element_fractions(&mesh, &v, &t, |p| p);
        assert!((volume(&inner) / exact - 1.0).abs() < 0.02, "{} against {exact}", volume(&inner));
        assert!(inner.iter().any(|(_, p)| *p < 1.0) && inner.iter().any(|(_, p)| *p == 1.0));
        // across the periodic x faces (x = 0 and 16): the same volume, on both sides
        let (v, t) = sphere(3.0, Point3::new(16.0, 0.0, 0.0));
        let image = |p: Point3<f64>| {
            let d = p.x - 16.0;
            Point3::new(16.0 + d - 16.0 * (d / 16.0).round(), p.y, p.z)
        };
        let across = element_fractions(&mesh, &v, &t, image);
        assert!((volume(&across) / volume(&inner) - 1.0).abs() < 0.01, "{}", volume(&across));
        let centres = |e: usize| mesh.element(e).iter().map(|&k| mesh.nodes[k][0]).sum::<f64>() / 8.0;
        assert!(
            across.iter().any(|(e, _)| centres(*e) < 8.0) && across.iter().any(|(e, _)| centres(*e) > 8.0)
        );
    }

    #[test]
    fn the_crossings_count_the_same_winding_number_as_the_solid_angles() {
        // a biconcave disc, tilted so that no face is aligned with the axes, and points spread
        // over its box; then points straight above and below its vertices and its edges' middles
        // (the ray through a vertex or along an edge in projection: the ties)
        let shape = ifem_rkpm::cell::EvansFung::physiological();
        let s = SurfaceMesh::evans_fung(&shape, 600).unwrap();
        let turn = nalgebra::Rotation3::from_euler_angles(0.3, -0.5, 0.2);
        let v: Vec<Point3<f64>> = s.vertices.iter().map(|p| turn * p).collect();
        let t = &s.triangles;
        let enclosure = Enclosure::new(&v, t);
        let mut points: Vec<Point3<f64>> = (0..4000)
            .map(|k| {
                let f = |m: u64| ((k as u64 * m) % 1009) as f64 / 1009.0 - 0.5;
                Point3::new(10.0 * f(389), 10.0 * f(577), 8.0 * f(811))
            })
            .collect();
        for (k, p) in v.iter().enumerate() {
            let q = v[t[k % t.len()][1]];
            let mid = Point3::from(0.5 * (p.coords + q.coords));
            points
                .extend([p, &mid].iter().flat_map(|c| [-0.3, 0.3].map(|dz| Point3::new(c.x, c.y, c.z + dz))));
        }
        let (mut inside, mut tie_inside) = (0, 0);
        for (k, p) in points.iter().enumerate() {
            let w = winding_number(&v, t, p).round() as i32;
            assert_eq!(enclosure.winding(p), w, "point {k} at {p}");
            if w != 0 {
                if k < 4000 { inside += 1 } else { tie_inside += 1 }
            }
        }
        // both sets test points on both sides
        assert!(inside > 200 && inside < 3800 && tie_inside > 100, "{inside} {tie_inside}");
    }

    #[test]
    fn a_degenerate_surface_encloses_nothing() {
        let v = vec![Point3::new(1.0, 2.0, 3.0); 4];
        let t = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
        let e = Enclosure::new(&v, &t);
        for p in [Point3::new(1.0, 2.0, 0.0), Point3::new(1.0, 2.0, 3.0), Point3::new(f64::NAN, 0.0, 0.0)] {
            assert_eq!(e.winding(&p), 0);
        }
        assert_eq!(Enclosure::new(&[], &[]).winding(&Point3::origin()), 0);
    }

    #[test]
    fn the_winding_number_is_one_inside_and_zero_outside() {
        let (v, t) = sphere(3.0, Point3::new(1.0, 2.0, 3.0));
        assert!((winding_number(&v, &t, &Point3::new(1.5, 2.0, 3.0)) - 1.0).abs() < 1e-9);
        assert!(winding_number(&v, &t, &Point3::new(5.0, 2.0, 3.0)).abs() < 1e-9);
    }
}
