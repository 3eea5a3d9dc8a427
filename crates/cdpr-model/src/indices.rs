//! Stiffness indices of MODEL §5 from K (closed forms for 2×2 and 3×3).
use super::eval::Indices;
use super::linalg::sym2_eigenvalues;
use super::robot::Kind;
use nalgebra::Matrix3;
use std::f64::consts::PI;

/// Indices of K; writes the compliance C = K⁻¹ into `c` (NaN where K is singular).
pub(crate) fn compute(kind: Kind, k: &Matrix3<f64>, c: &mut Matrix3<f64>) -> Indices {
    match kind {
        Kind::T2 => planar(k, c),
        Kind::R1T2 => spatial(k, c),
    }
}

fn planar(k: &Matrix3<f64>, c: &mut Matrix3<f64>) -> Indices {
    let (a, b, d) = (k[(0, 0)], k[(0, 1)], k[(1, 1)]);
    let det = a * d - b * b;
    let mut idx = Indices {
        energy_x: 0.5 * a,
        energy_y: 0.5 * d,
        positive_definite: a > 0.0 && det > 0.0,
        ..Indices::default()
    };
    let (lmin, lmax) = sym2_eigenvalues(a, b, d);
    idx.kappa = if lmax != 0.0 { lmin / lmax } else { f64::NAN };
    idx.ellipse_area = PI * det;
    if det != 0.0 {
        let inv = 1.0 / det;
        c[(0, 0)] = d * inv;
        c[(0, 1)] = -b * inv;
        c[(1, 0)] = -b * inv;
        c[(1, 1)] = a * inv;
        // k_d(u) = 1/(uᵀCu);  k_e(u) = 1/|Cu|.
        idx.kx = det / d;
        idx.ky = det / a;
        idx.ke_x = det.abs() / (d * d + b * b).sqrt();
        idx.ke_y = det.abs() / (a * a + b * b).sqrt();
    }
    idx
}

fn spatial(k: &Matrix3<f64>, c: &mut Matrix3<f64>) -> Indices {
    let (a, b, e) = (k[(0, 0)], k[(0, 1)], k[(0, 2)]);
    let (d, f, g) = (k[(1, 1)], k[(1, 2)], k[(2, 2)]);
    // Cofactors of the symmetric K.
    let c00 = d * g - f * f;
    let c01 = e * f - b * g;
    let c02 = b * f - d * e;
    let c11 = a * g - e * e;
    let c12 = b * e - a * f;
    let c22 = a * d - b * b;
    let det = a * c00 + b * c01 + e * c02;
    let mut idx = Indices {
        energy_x: 0.5 * a,
        energy_y: 0.5 * d,
        energy_rz: 0.5 * g,
        // Sylvester's criterion.
        positive_definite: a > 0.0 && c22 > 0.0 && det > 0.0,
        ..Indices::default()
    };
    if det != 0.0 {
        let inv = 1.0 / det;
        let cm = [[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]];
        for (p, row) in cm.iter().enumerate() {
            for (q, v) in row.iter().enumerate() {
                c[(p, q)] = v * inv;
            }
        }
        idx.kx = det / c00;
        idx.ky = det / c11;
        idx.krz = det / c22;
    }
    // Unit-homogenised translational part (3.39–3.47): S = G_f G_fᵀ with G_f = [K11 K12].
    let s00 = a * a + b * b + e * e;
    let s01 = a * b + b * d + e * f;
    let s11 = b * b + d * d + f * f;
    let sdet = s00 * s11 - s01 * s01;
    let (l1, l2) = sym2_eigenvalues(s00, s01, s11);
    let (smin, smax) = (l1.max(0.0).sqrt(), l2.max(0.0).sqrt());
    idx.kappa = if smax > 0.0 { smin / smax } else { f64::NAN };
    idx.ellipse_area = PI * smin * smax;
    if sdet > 0.0 {
        // k_e(u) = σ₁σ₂ / sqrt(σ₁²(u·ν₂)² + σ₂²(u·ν₁)²) = 1 / sqrt(uᵀ S⁻¹ u).
        idx.ke_x = (sdet / s11).sqrt();
        idx.ke_y = (sdet / s00).sqrt();
    }
    idx
}
