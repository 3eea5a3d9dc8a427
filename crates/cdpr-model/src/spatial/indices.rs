//! Spatial stiffness indices of MODEL-SPATIAL §5 from K.
//!
//! Directional stiffness and deflections use `C = K⁻¹` of K itself; eigenvalues, κ, the
//! ellipsoid, k_e and positive definiteness use `K_s = ½ (K + Kᵀ)`.
use nalgebra::Matrix6;
use std::f64::consts::PI;

pub(super) const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// Stiffness indices of one spatial pose. NaN where undefined (rotational entries for
/// 3T, compliance-based entries when K is singular, everything when infeasible).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialIndices {
    /// Directional stiffness `1/(e_jᵀ C e_j)` along X, Y, Z (N/m) and about X, Y, Z
    /// (N·m/rad; NaN for 3T).
    pub k_dir: [f64; 6],
    /// Single-dimensional stiffness along X, Y, Z (N/m): `1/|C e_j|` (3T); from the
    /// unit-homogenised translational ellipsoid `K11 K11ᵀ + K12 K12ᵀ` of K_s (3R3T).
    pub k_e: [f64; 3],
    /// `λ_min/λ_max` of K_s (3T), `σ_min/σ_max` of the translational part (3R3T).
    pub kappa: f64,
    /// `(4/3) π λ₁λ₂λ₃` (3T), `(4/3) π σ₁σ₂σ₃` (3R3T).
    pub ellipsoid_volume: f64,
    /// `½ K_jj`: elastic energy of a unit deflection along X, Y, Z, about X, Y, Z.
    pub energy: [f64; 6],
    /// K_s positive definite.
    pub positive_definite: bool,
}

impl Default for SpatialIndices {
    fn default() -> Self {
        SpatialIndices {
            k_dir: [f64::NAN; 6],
            k_e: [f64::NAN; 3],
            kappa: f64::NAN,
            ellipsoid_volume: f64::NAN,
            energy: [f64::NAN; 6],
            positive_definite: false,
        }
    }
}

#[inline]
pub(crate) fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// Cofactor matrix: `cof[p][q] = (−1)^{p+q} M_pq`, so `adj = cofᵀ` and
/// `det = Σ_q a[p][q] cof[p][q]`.
#[inline]
pub(crate) fn cofactors3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for p in 0..3 {
        let (p1, p2) = ((p + 1) % 3, (p + 2) % 3);
        for q in 0..3 {
            let (q1, q2) = ((q + 1) % 3, (q + 2) % 3);
            // Cyclic indices carry the sign (−1)^{p+q} themselves.
            c[p][q] = a[p1][q1] * a[p2][q2] - a[p1][q2] * a[p2][q1];
        }
    }
    c
}

/// Eigenvalues of a symmetric 3 × 3 matrix, ascending (closed form, Smith 1961).
pub(crate) fn sym3_eigenvalues(a: &[[f64; 3]; 3]) -> [f64; 3] {
    let p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let (d0, d1, d2) = (a[0][0] - q, a[1][1] - q, a[2][2] - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    if p2 == 0.0 {
        return [q; 3];
    }
    let p = (p2 / 6.0).sqrt();
    let ip = 1.0 / p;
    let b = [
        [d0 * ip, a[0][1] * ip, a[0][2] * ip],
        [a[1][0] * ip, d1 * ip, a[1][2] * ip],
        [a[2][0] * ip, a[2][1] * ip, d2 * ip],
    ];
    let r = (0.5 * det3(&b)).clamp(-1.0, 1.0);
    let (sn, cs) = (r.acos() / 3.0).sin_cos();
    let hi = q + 2.0 * p * cs;
    // 2 cos(φ + 2π/3) = −cos φ − √3 sin φ.
    let lo = q - p * (cs + SQRT_3 * sn);
    [lo, 3.0 * q - hi - lo, hi]
}

/// Cholesky test of positive definiteness of the symmetric m × m leading block.
fn is_pd(s: &[[f64; 6]; 6], m: usize) -> bool {
    let mut l = [[0.0f64; 6]; 6];
    for i in 0..m {
        for j in 0..=i {
            let mut v = s[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            if i == j {
                if v <= 0.0 {
                    return false;
                }
                l[i][i] = v.sqrt();
            } else {
                l[i][j] = v / l[j][j];
            }
        }
    }
    true
}

/// `a⁻¹` of a 3 × 3 matrix by its cofactors; `None` unless `|det a|` exceeds 1e-10 of its
/// Hadamard bound `Π |row|` (a worse-conditioned block is left to [`inverse6`]).
#[inline]
fn inverse3_well_conditioned(a: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let cof = cofactors3(a);
    let det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2];
    let row = |r: &[f64; 3]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let well = det.abs() > 1e-10 * (row(&a[0]) * row(&a[1]) * row(&a[2]));
    // (Also false for a NaN.)
    if !well {
        return None;
    }
    let inv = 1.0 / det;
    let mut out = [[0.0; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            out[p][q] = cof[q][p] * inv;
        }
    }
    Some(out)
}

#[inline]
fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            c[p][q] = a[p][0] * b[0][q] + a[p][1] * b[1][q] + a[p][2] * b[2][q];
        }
    }
    c
}

/// `K⁻¹` by 3 × 3 blocks, `K = [[A, B], [Γ, D]]` with the Schur complement
/// `S = D − Γ A⁻¹ B`:
///
/// ```text
/// K⁻¹ = [[A⁻¹ − X C₂₁, −X S⁻¹], [C₂₁ = −S⁻¹ Y, S⁻¹]],   X = A⁻¹ B,  Y = Γ A⁻¹
/// ```
///
/// About half the arithmetic of [`inverse6`] and no pivot search. For a symmetric
/// positive-definite K, A and S are no worse conditioned than K (Schur complements of an
/// SPD matrix interlace), so the blocks lose no more digits than pivoting would; `None`
/// when A or S is ill-conditioned by the Hadamard test (or not finite): use [`inverse6`].
fn inverse6_blocks(k: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let blk = |r0: usize, c0: usize| -> [[f64; 3]; 3] {
        std::array::from_fn(|p| std::array::from_fn(|q| k[(r0 + p, c0 + q)]))
    };
    let (a, b, g, d) = (blk(0, 0), blk(0, 3), blk(3, 0), blk(3, 3));
    let ai = inverse3_well_conditioned(&a)?;
    let x = mul3(&ai, &b);
    let y = mul3(&g, &ai);
    let gx = mul3(&g, &x);
    let s: [[f64; 3]; 3] = std::array::from_fn(|p| std::array::from_fn(|q| d[p][q] - gx[p][q]));
    let si = inverse3_well_conditioned(&s)?;
    let xs = mul3(&x, &si);
    let sy = mul3(&si, &y);
    let xsy = mul3(&x, &sy);
    let mut out = Matrix6::zeros();
    for p in 0..3 {
        for q in 0..3 {
            out[(p, q)] = ai[p][q] + xsy[p][q];
            out[(p, 3 + q)] = -xs[p][q];
            out[(3 + p, q)] = -sy[p][q];
            out[(3 + p, 3 + q)] = si[p][q];
        }
    }
    Some(out)
}

/// `K⁻¹` of a 6 × 6 matrix by Gauss–Jordan elimination with partial pivoting; `None`
/// when a pivot is zero or not finite (K singular).
fn inverse6(k: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    // Rows of [K | I].
    let mut a = [[0.0f64; 12]; 6];
    for (p, row) in a.iter_mut().enumerate() {
        for q in 0..6 {
            row[q] = k[(p, q)];
        }
        row[6 + p] = 1.0;
    }
    for c in 0..6 {
        let mut piv = c;
        for r in c + 1..6 {
            if a[r][c].abs() > a[piv][c].abs() {
                piv = r;
            }
        }
        a.swap(c, piv);
        let d = a[c][c];
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let inv = 1.0 / d;
        let pivot_row = a[c];
        for (r, row) in a.iter_mut().enumerate() {
            if r == c {
                continue;
            }
            let f = row[c] * inv;
            for q in c..12 {
                row[q] -= f * pivot_row[q];
            }
        }
        for v in a[c][c..].iter_mut() {
            *v *= inv;
        }
    }
    let mut out = Matrix6::zeros();
    for p in 0..6 {
        for q in 0..6 {
            out[(p, q)] = a[p][6 + q];
        }
    }
    Some(out)
}

/// Indices of K (the M × M block of `k`); writes `C = K⁻¹` into `c` (NaN when singular).
pub(crate) fn compute<const M: usize>(k: &Matrix6<f64>, c: &mut Matrix6<f64>) -> SpatialIndices {
    let mut ks = [[0.0f64; 6]; 6];
    for p in 0..M {
        for q in 0..M {
            ks[p][q] = 0.5 * (k[(p, q)] + k[(q, p)]);
        }
    }
    let mut idx = SpatialIndices {
        // 3T: the leading minors below (Sylvester); 3R3T: Cholesky.
        positive_definite: M == 6 && is_pd(&ks, M),
        ..SpatialIndices::default()
    };
    for j in 0..M {
        idx.energy[j] = 0.5 * k[(j, j)];
    }
    if M == 3 {
        let mut k3 = [[0.0; 3]; 3];
        let mut s3 = [[0.0; 3]; 3];
        for p in 0..3 {
            for q in 0..3 {
                k3[p][q] = k[(p, q)];
                s3[p][q] = ks[p][q];
            }
        }
        let det = det3(&k3);
        if det != 0.0 {
            let cof = cofactors3(&k3);
            let inv = 1.0 / det;
            for p in 0..3 {
                for q in 0..3 {
                    c[(p, q)] = cof[q][p] * inv;
                }
            }
            for j in 0..3 {
                idx.k_dir[j] = 1.0 / c[(j, j)];
                let col =
                    (c[(0, j)] * c[(0, j)] + c[(1, j)] * c[(1, j)] + c[(2, j)] * c[(2, j)]).sqrt();
                idx.k_e[j] = 1.0 / col;
            }
        }
        let ev = sym3_eigenvalues(&s3);
        idx.kappa = if ev[2] != 0.0 {
            ev[0] / ev[2]
        } else {
            f64::NAN
        };
        let det_s = det3(&s3);
        idx.positive_definite =
            s3[0][0] > 0.0 && s3[0][0] * s3[1][1] - s3[0][1] * s3[1][0] > 0.0 && det_s > 0.0;
        idx.ellipsoid_volume = 4.0 / 3.0 * PI * det_s;
    } else {
        if let Some(inv) = inverse6_blocks(k).or_else(|| inverse6(k)) {
            *c = inv;
            for j in 0..6 {
                idx.k_dir[j] = 1.0 / c[(j, j)];
            }
        }
        // S = G Gᵀ = K11 K11ᵀ + K12 K12ᵀ with G = K_s[0:3, 0:6].
        let mut s = [[0.0; 3]; 3];
        for p in 0..3 {
            for q in p..3 {
                let mut v = 0.0;
                for r in 0..6 {
                    v += ks[p][r] * ks[q][r];
                }
                s[p][q] = v;
                s[q][p] = v;
            }
        }
        let ev = sym3_eigenvalues(&s);
        let (smin, smax) = (ev[0].max(0.0).sqrt(), ev[2].max(0.0).sqrt());
        idx.kappa = if smax > 0.0 { smin / smax } else { f64::NAN };
        let det = det3(&s);
        idx.ellipsoid_volume = 4.0 / 3.0 * PI * det.max(0.0).sqrt();
        if det > 0.0 {
            // k_e(e_j) = 1/sqrt(e_jᵀ S⁻¹ e_j) = sqrt(det S / cof_jj).
            let cof = cofactors3(&s);
            for j in 0..3 {
                idx.k_e[j] = (det / cof[j][j]).sqrt();
            }
        }
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    /// A K-like matrix: symmetric positive definite plus a skew part in the rotational
    /// block (the moment term of MODEL-SPATIAL §4), entries of mixed scale.
    fn k_like(rng: &mut StdRng) -> Matrix6<f64> {
        let g = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let scale = Matrix6::from_diagonal(&nalgebra::Vector6::new(1e4, 1e4, 1e4, 1e2, 1e2, 1e2));
        let mut k = scale * (g * g.transpose() + Matrix6::identity() * 0.1) * scale;
        for (p, q) in [(3, 4), (3, 5), (4, 5)] {
            let w = rng.random_range(-50.0..50.0);
            k[(p, q)] += w;
            k[(q, p)] -= w;
        }
        k
    }

    /// The block inverse equals Gauss–Jordan's within 1e-10 of max|C| (in practice both
    /// are round-off apart) and K C = I within 1e-10.
    #[test]
    fn block_inverse_matches_gauss_jordan() {
        let mut rng = StdRng::seed_from_u64(6);
        for t in 0..500 {
            let k = k_like(&mut rng);
            let want = inverse6(&k).unwrap();
            let got = inverse6_blocks(&k).unwrap_or_else(|| panic!("case {t}: no block inverse"));
            let cmax = want.amax();
            assert!(
                (got - want).amax() <= 1e-10 * cmax,
                "case {t}: {:e} vs max|C| {cmax:e}",
                (got - want).amax()
            );
            let id = k * got;
            assert!(
                (id - Matrix6::identity()).amax() <= 1e-10,
                "case {t}: K C − I"
            );
        }
    }

    /// An ill-conditioned or singular A block or Schur complement, or a NaN, yields no
    /// block inverse (the caller falls back to pivoting); K singular stays singular.
    #[test]
    fn block_inverse_declines_bad_blocks() {
        let mut rng = StdRng::seed_from_u64(7);
        let k = k_like(&mut rng);
        // A = 0 while K is invertible: the indices still come from the pivoting inverse.
        let mut kz = k;
        for p in 0..3 {
            for q in 0..3 {
                kz[(p, q)] = 0.0;
            }
        }
        assert!(inverse6_blocks(&kz).is_none(), "A = 0");
        let c = compute::<6>(&kz, &mut Matrix6::from_element(f64::NAN));
        let want = inverse6(&kz).unwrap();
        assert!((1.0 / want[(0, 0)] - c.k_dir[0]).abs() <= 1e-12 * c.k_dir[0].abs());
        let mut sing = k;
        for q in 0..6 {
            sing[(5, q)] = sing[(4, q)];
        }
        assert!(inverse6_blocks(&sing).is_none(), "S singular");
        let mut nan = k;
        nan[(2, 2)] = f64::NAN;
        assert!(inverse6_blocks(&nan).is_none(), "NaN");
        assert!(inverse6(&nan).is_none(), "NaN (pivoting)");
    }
}
