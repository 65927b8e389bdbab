//! Rigid motions in 3D about a reference point: the six-mode basis and the arm (cross-product)
//! matrix.
//!
//! A rigid velocity at arm `r` from the reference point is `u(r) = V + Ω × r`, `V` the translation
//! and `Ω` the angular velocity. Its six modes, `k = 0..6`, are the translations `e_a` (`k = a`)
//! and the rotations `e_a × r` (`k = 3 + a`), and `Ω × r = M(r) Ω` with the arm matrix
//! `M(r) = −[r]×`, whose column `a` is the rotation mode `e_a × r`. Two identities serve
//! least-squares fits of a rigid motion: `M(r)ᵀ v = r × v` and `M(r)ᵀ M(r) = |r|² I − r rᵀ`.
//!
//! Used by the coarse space of [`crate::deflation`] and the tie of [`crate::tie`].

/// Number of rigid modes in 3D: three translations, then three rotations.
pub const MODES: usize = 6;

/// The arm matrix `M(r) = −[r]×`, row-major (`m[row][column]`), with `Ω × r = M(r) Ω` for every
/// `Ω`:
///
/// ```text
///        ⎡  0    r_z  −r_y ⎤
/// M(r) = ⎢ −r_z   0    r_x ⎥
///        ⎣  r_y  −r_x   0  ⎦
/// ```
pub fn arm_matrix(r: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, r[2], -r[1]], [-r[2], 0.0, r[0]], [r[1], -r[0], 0.0]]
}

/// The velocity of rigid mode `k` at arm `r`: the translation `e_k` for `k < 3`, the rotation
/// `e_(k−3) × r` (column `k − 3` of [`arm_matrix`]) for `3 ≤ k < 6`.
///
/// # Panics
/// If `k ≥ 6` ([`MODES`]).
pub fn mode_velocity(k: usize, r: [f64; 3]) -> [f64; 3] {
    match k {
        0..=2 => {
            let mut v = [0.0; 3];
            v[k] = 1.0;
            v
        }
        3..=5 => {
            let m = arm_matrix(r);
            [m[0][k - 3], m[1][k - 3], m[2][k - 3]]
        }
        _ => panic!("rigid mode {k} is not in 0..{MODES}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};
    use proptest::prelude::*;

    fn times(m: [[f64; 3]; 3], w: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| (0..3).map(|c| m[a][c] * w[c]).sum())
    }

    #[test]
    fn arm_matrix_is_the_cross_product() {
        let (r, w) = ([0.3, -1.2, 2.0], [0.7, 0.1, -0.4]);
        let m = arm_matrix(r);
        let cross = [w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]];
        for a in 0..3 {
            let mw: f64 = (0..3).map(|c| m[a][c] * w[c]).sum();
            assert!((mw - cross[a]).abs() < 1e-15);
        }
    }

    #[test]
    fn modes_by_hand() {
        let r = [1.0, 2.0, 3.0];
        assert_eq!(mode_velocity(0, r), [1.0, 0.0, 0.0]);
        assert_eq!(mode_velocity(1, r), [0.0, 1.0, 0.0]);
        assert_eq!(mode_velocity(2, r), [0.0, 0.0, 1.0]);
        // e_x × r = (0, −r_z, r_y), e_y × r = (r_z, 0, −r_x), e_z × r = (−r_y, r_x, 0)
        assert_eq!(mode_velocity(3, r), [0.0, -3.0, 2.0]);
        assert_eq!(mode_velocity(4, r), [3.0, 0.0, -1.0]);
        assert_eq!(mode_velocity(5, r), [-2.0, 1.0, 0.0]);
    }

    #[test]
    #[should_panic(expected = "rigid mode 6")]
    fn a_seventh_mode_panics() {
        mode_velocity(6, [0.0; 3]);
    }

    proptest! {
        #[test]
        fn modes_and_arm_matrix_match_nalgebra(r in prop::array::uniform3(-10.0f64..10.0),
                                               w in prop::array::uniform3(-10.0f64..10.0),
                                               v in prop::array::uniform3(-10.0f64..10.0)) {
            let (rv, wv, vv) = (Vector3::from(r), Vector3::from(w), Vector3::from(v));
            let close = |a: [f64; 3], b: Vector3<f64>| (Vector3::from(a) - b).norm() <= 1e-12 * (1.0 + b.norm());
            for a in 0..3 {
                prop_assert_eq!(Vector3::from(mode_velocity(a, r)), Vector3::ith(a, 1.0));
                prop_assert!(close(mode_velocity(3 + a, r), Vector3::ith(a, 1.0).cross(&rv)));
            }
            let m = arm_matrix(r);
            prop_assert!(close(times(m, w), wv.cross(&rv)));
            // the least-squares identities: Mᵀ v = r × v, Mᵀ M = |r|² I − r rᵀ
            let mt = Matrix3::from_row_slice(m.as_flattened()).transpose();
            prop_assert!((mt * vv - rv.cross(&vv)).norm() <= 1e-12 * (1.0 + rv.cross(&vv).norm()));
            let inertia = Matrix3::identity() * rv.norm_squared() - rv * rv.transpose();
            prop_assert!((mt * mt.transpose() - inertia).norm() <= 1e-12 * (1.0 + inertia.norm()));
        }
    }
}
