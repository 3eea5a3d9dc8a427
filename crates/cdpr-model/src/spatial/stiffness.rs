//! The complete spatial stiffness matrix of MODEL-SPATIAL §4, as computed.
//!
//! Per cable, with `w = b × u`, `P = I − u uᵀ`, `B = [b]×` (so `P B = B + u wᵀ` and
//! `B P B = b bᵀ − |b|² I + w wᵀ`):
//!
//! ```text
//! K_pp += k u uᵀ + (τ/l) P
//! K_pθ += k u wᵀ − (τ/l) (B + u wᵀ)                  K_θp = K_pθᵀ
//! K_θθ += k w wᵀ − (τ/l) (b bᵀ − |b|² I + w wᵀ) + τ (b uᵀ − (u·b) I)
//! ```
use super::SpatialGeometry;
use crate::eval::StiffnessForm;
use crate::robot::MAX_CABLES;
use nalgebra::Matrix6;

/// `[b]×`, with `[b]× v = b × v`.
#[inline]
pub(crate) fn cross_matrix(b: &[f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -b[2], b[1]], [b[2], 0.0, -b[0]], [-b[1], b[0], 0.0]]
}

/// The first three rows of the tension part of K (which are also those of K_s) per unit
/// tension: `[P, −(B + u wᵀ)] / l` (3R3T), `P / l` (3T).
#[inline]
pub(crate) fn unit_tension_rows<const M: usize>(
    u: &[f64; 3],
    b: &[f64; 3],
    il: f64,
) -> [[f64; M]; 3] {
    let mut t = [[0.0; M]; 3];
    for p in 0..3 {
        for q in 0..3 {
            let d = if p == q { 1.0 } else { 0.0 };
            t[p][q] = (d - u[p] * u[q]) * il;
        }
    }
    if M == 6 {
        let bx = cross_matrix(b);
        let w = [
            b[1] * u[2] - b[2] * u[1],
            b[2] * u[0] - b[0] * u[2],
            b[0] * u[1] - b[1] * u[0],
        ];
        for p in 0..3 {
            for q in 0..3 {
                t[p][3 + q] = -(bx[p][q] + u[p] * w[q]) * il;
            }
        }
    }
    t
}

/// K for tensions `tau` (kernel slots). Writes the M × M block of `k`; the rest stays 0.
pub(crate) fn stiffness<const M: usize>(
    geo: &SpatialGeometry<M>,
    tau: &[f64; MAX_CABLES],
    form: StiffnessForm,
    k: &mut Matrix6<f64>,
) {
    let complete = form == StiffnessForm::Complete;
    // `a`: upper triangle of k JᵀJ + K_pp + K_pθ (symmetric once mirrored);
    // `tt`: the whole tension part of K_θθ (not symmetric).
    let mut a = [[0.0f64; 6]; 6];
    let mut tt = [[0.0f64; 3]; 3];
    for s in 0..geo.n.min(MAX_CABLES) {
        let (u, b, row, kq) = (&geo.u[s], &geo.b[s], &geo.j[s], geo.k[s]);
        for p in 0..M {
            for q in p..M {
                a[p][q] += kq * row[p] * row[q];
            }
        }
        if !complete {
            continue;
        }
        let (t, tl) = (tau[s], tau[s] * geo.il[s]);
        for p in 0..3 {
            for q in p..3 {
                let d = if p == q { 1.0 } else { 0.0 };
                a[p][q] += tl * (d - u[p] * u[q]);
            }
        }
        if M == 6 {
            let w = [row[3], row[4], row[5]];
            let bx = cross_matrix(b);
            let ub = u[0] * b[0] + u[1] * b[1] + u[2] * b[2];
            let bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
            for p in 0..3 {
                for q in 0..3 {
                    let d = if p == q { 1.0 } else { 0.0 };
                    a[p][3 + q] -= tl * (bx[p][q] + u[p] * w[q]);
                    tt[p][q] +=
                        -tl * (b[p] * b[q] - bb * d + w[p] * w[q]) + t * (b[p] * u[q] - ub * d);
                }
            }
        }
    }
    for p in 0..M {
        for q in p..M {
            k[(p, q)] = a[p][q];
            k[(q, p)] = a[p][q];
        }
    }
    if M == 6 {
        for p in 0..3 {
            for q in 0..3 {
                k[(3 + p, 3 + q)] += tt[p][q];
            }
        }
    }
}
