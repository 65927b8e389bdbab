//! Geometric nested dissection: a fill-reducing elimination order for matrices whose unknowns sit
//! at points in space (finite element nodes).
//!
//! The points are split at the median of one axis; the smaller of the two one-sided boundaries
//! between the halves (points of one half with a matrix entry into the other) is the separator,
//! eliminated after both halves, which are ordered the same way recursively (George, SIAM J.
//! Numer. Anal. 10, 1973; the coordinate-bisection variant of e.g. Heath & Raghavan, SIAM J.
//! Matrix Anal. Appl. 16, 1995). Each level tries every axis and keeps the smallest separator,
//! so graded, anisotropic and periodic meshes (where a cut also crosses the periodic seam) choose
//! their cut by what it costs. On a 3D grid of N points the factor then has O(N^{4/3}) entries;
//! on the fluid's box meshes (5.6k → 88k nodes) measured N^1.4 against faer's approximate minimum
//! degree's N^1.55, half the memory at 88k nodes (`benches/RESULTS.md`).
//!
//! Unknowns of one point stay together; unknowns without a point (e.g. rigid-body unknowns
//! coupled to many others) are eliminated last.

use sprs::CsMat;

use crate::error::{LinalgError, Result};

/// Points per leaf of the dissection, ordered as they come.
const LEAF: usize = 48;

/// The elimination order (new position → original unknown) of the symmetric pattern `a` whose
/// unknown `i` sits at point `point[i]` (`None`: eliminated last) with coordinates
/// `coords[point]`.
pub fn nested_dissection(a: &CsMat<f64>, point: &[Option<usize>], coords: &[[f64; 3]]) -> Result<Vec<usize>> {
    let n = a.rows();
    if a.cols() != n || point.len() != n {
        return Err(LinalgError::DimensionMismatch {
            expected: n,
            got: point.len(),
            what: "nested dissection: one point (or none) per unknown of a square matrix",
        });
    }
    let np = coords.len();
    if let Some(p) = point.iter().flatten().find(|p| **p >= np) {
        return Err(LinalgError::DimensionMismatch {
            expected: np,
            got: *p + 1,
            what: "nested dissection: point index beyond the coordinates",
        });
    }
    // the points' graph: an edge where the matrix couples unknowns of two points
    let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); np];
    for (i, row) in a.outer_iterator().enumerate() {
        let Some(p) = point[i] else { continue };
        for (j, _) in row.iter() {
            if let Some(q) = point[j] {
                if q != p {
                    adjacency[p].push(q as u32);
                }
            }
        }
    }
    for list in &mut adjacency {
        list.sort_unstable();
        list.dedup();
    }
    let mut used = vec![false; np];
    point.iter().flatten().for_each(|&p| used[p] = true);
    let all: Vec<usize> = (0..np).filter(|&p| used[p]).collect();
    let mut side = vec![0u8; np];
    let mut order = Vec::with_capacity(all.len());
    dissect(all, &adjacency, coords, &mut side, &mut order);
    // unknowns point by point, then those without one
    let mut of_point: Vec<Vec<usize>> = vec![Vec::new(); np];
    let mut last = Vec::new();
    for (i, p) in point.iter().enumerate() {
        match p {
            Some(p) => of_point[*p].push(i),
            None => last.push(i),
        }
    }
    let mut out = Vec::with_capacity(n);
    for p in order {
        out.extend_from_slice(&of_point[p]);
    }
    out.extend(last);
    Ok(out)
}

/// A cut of a point set: the two parts and the separator between them.
struct Cut {
    a: Vec<usize>,
    b: Vec<usize>,
    separator: Vec<usize>,
}

/// The median cut of `set` normal to `axis`, its separator the smaller one-sided boundary.
/// `side` is scratch (0 outside the set on entry and on return).
fn cut(set: &[usize], axis: usize, adj: &[Vec<u32>], coords: &[[f64; 3]], side: &mut [u8]) -> Cut {
    let mut sorted = set.to_vec();
    let mid = sorted.len() / 2;
    sorted.select_nth_unstable_by(mid, |&p, &q| coords[p][axis].total_cmp(&coords[q][axis]).then(p.cmp(&q)));
    let (lo, hi) = sorted.split_at(mid);
    lo.iter().for_each(|&p| side[p] = 1);
    hi.iter().for_each(|&p| side[p] = 2);
    // the points of one half with an edge into the other
    let boundary = |half: &[usize], other: u8, side: &[u8]| -> Vec<usize> {
        half.iter().copied().filter(|&p| adj[p].iter().any(|&q| side[q as usize] == other)).collect()
    };
    let (b_lo, b_hi) = (boundary(lo, 2, side), boundary(hi, 1, side));
    let lo_side = b_lo.len() <= b_hi.len();
    let separator = if lo_side { b_lo } else { b_hi };
    separator.iter().for_each(|&p| side[p] = 3);
    let keep =
        |half: &[usize], side: &[u8]| half.iter().copied().filter(|&p| side[p] != 3).collect::<Vec<_>>();
    let (a, b) = if lo_side { (keep(lo, side), hi.to_vec()) } else { (lo.to_vec(), keep(hi, side)) };
    set.iter().for_each(|&p| side[p] = 0);
    Cut { a, b, separator }
}

/// Appends the elimination order of `set` to `order`: both parts of the cut with the smallest
/// separator over the three axes, recursively, then the separator.
fn dissect(set: Vec<usize>, adj: &[Vec<u32>], coords: &[[f64; 3]], side: &mut [u8], order: &mut Vec<usize>) {
    if set.len() <= LEAF {
        order.extend(set);
        return;
    }
    let best = (0..3)
        .map(|axis| cut(&set, axis, adj, coords, side))
        .min_by_key(|c| c.separator.len())
        .expect("three axes");
    if best.a.is_empty() || best.b.is_empty() {
        // nothing left to separate (a part is all separator): keep the order
        order.extend(best.a);
        order.extend(best.b);
        order.extend(best.separator);
        return;
    }
    dissect(best.a, adj, coords, side, order);
    dissect(best.b, adj, coords, side, order);
    order.extend(best.separator);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model;

    #[test]
    fn the_order_is_a_permutation_with_pointless_unknowns_last() {
        let sp = model::stokes_saddle_point(6, 0.1, true);
        let n = sp.matrix.rows();
        let coords: Vec<[f64; 3]> =
            (0..n).map(|i| [(i % 7) as f64, ((i / 7) % 7) as f64, (i / 49) as f64]).collect();
        let point: Vec<Option<usize>> = (0..n).map(|i| if i % 11 == 0 { None } else { Some(i) }).collect();
        let order = nested_dissection(&sp.matrix, &point, &coords).unwrap();
        let mut seen = vec![false; n];
        order.iter().for_each(|&i| seen[i] = true);
        assert!(seen.iter().all(|s| *s) && order.len() == n);
        let tail: Vec<usize> = (0..n).filter(|i| i % 11 == 0).collect();
        assert_eq!(&order[n - tail.len()..], tail.as_slice());
    }
}
