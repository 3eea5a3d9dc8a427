//! Natural frequencies and sagging cables (MODEL-DYNAMICS.md).
//!
//! * §1 the mass matrix about the platform point p (the centre of mass): `m I` for a
//!   point mass, `diag(m, m, I_zz)` for 1R2T, `[[m I, 0], [0, R I_c Rᵀ]]` for 3R3T, plus
//!   Rayleigh's cable-mass term `Σ (μ l_i / 3) J_iᵀ J_i` when asked;
//! * §2 the natural frequencies of `K_s v = ω² M v` by Cholesky `M = L Lᵀ` and the
//!   symmetric eigenvalues of `L⁻¹ K_s L⁻ᵀ` (K is never inverted);
//! * §3 Ernst's sag-corrected cable stiffness at the mid-span tension, applied by the
//!   pose kernels after the tensions are chosen (so to K, every index and the
//!   frequencies).
//!
//! A robot carries its [`Dynamics`] (set with [`Robot::with_inertia`],
//! [`Robot::with_cable_mass`] and [`Robot::in_plane`]); with none set, every kernel
//! computes exactly what it did before.
use super::Kind;
use super::error::ModelError;
use super::eval::{Geometry, Oriented, PoseResult, Status};
use super::robot::{JamState, MAX_CABLES, Robot, jam_state};
use super::space::{Dim, RobotKind, Space};
use super::spatial::{SpatialGeometry, SpatialKind, SpatialPoseResult};
use nalgebra::{Matrix2, Matrix3, Matrix6, SMatrix};
use std::f64::consts::PI;

/// The plane of a planar robot: gravity along −y in it (`Vertical`, the default), or
/// out of it (`Horizontal`: no in-plane load, the mass still moves, cables sag out of
/// the plane).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Plane {
    #[default]
    Vertical,
    Horizontal,
}

impl Plane {
    /// The spec spelling: `vertical`, `horizontal`.
    pub fn as_str(self) -> &'static str {
        match self {
            Plane::Vertical => "vertical",
            Plane::Horizontal => "horizontal",
        }
    }
}

/// What a robot knows of its dynamics, by intact-cable index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dynamics {
    /// `I_c` about the centre of mass in the platform frame (1R2T: `I_zz` at `[2][2]`).
    pub inertia: Option<Matrix3<f64>>,
    /// μ of each cable whose stiffness sags (Ernst); 0 for a straight cable.
    pub sag_mu: [f64; MAX_CABLES],
    /// Some cable sags: the kernels apply [`ernst_stiffness`] (one flag per pose).
    pub sag: bool,
    /// EA of each cable (for [`ernst_stiffness`]).
    pub sag_ea: [f64; MAX_CABLES],
    /// μ of each cable in the Rayleigh term of M; 0 when the term is off.
    pub mass_mu: [f64; MAX_CABLES],
    pub plane: Plane,
}

impl Dynamics {
    /// No inertia, straight massless cables, vertical plane: today's robot.
    pub(crate) const NONE: Dynamics = Dynamics {
        inertia: None,
        sag_mu: [0.0; MAX_CABLES],
        sag: false,
        sag_ea: [0.0; MAX_CABLES],
        mass_mu: [0.0; MAX_CABLES],
        plane: Plane::Vertical,
    };
}

/// Ernst's equivalent stiffness of a sagging cable (MODEL-DYNAMICS §3):
/// `k / (1 + (μ g s)² EA / (12 τ̄³))` for straight stiffness `k`, mass per length `mu`,
/// span across gravity `span` and mid-span tension `tau_mid`. `k` itself (the same bits)
/// when `mu` or `g` is 0; 0 when `tau_mid ≤ 0` (the cable hangs slack).
#[inline]
pub fn ernst_stiffness(k: f64, ea: f64, mu: f64, g: f64, span: f64, tau_mid: f64) -> f64 {
    let w = mu * g * span;
    if w == 0.0 {
        return k;
    }
    if tau_mid <= 0.0 {
        return 0.0;
    }
    k / (1.0 + w * w * ea / (12.0 * tau_mid * tau_mid * tau_mid))
}

/// The tension at mid-span, `τ + ½ μ g rise` with `rise = a_up − P_up` (the anchor's
/// height above the platform end).
#[inline]
pub fn mid_span_tension(tau: f64, mu: f64, g: f64, rise: f64) -> f64 {
    tau + 0.5 * mu * g * rise
}

/// The natural frequencies of one pose in Hz, ascending: the first `n` (= M) of `hz`;
/// NaN where there are none (not a map pose, or M is not positive definite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frequencies {
    pub n: usize,
    pub hz: [f64; 6],
}

impl Default for Frequencies {
    fn default() -> Self {
        Frequencies {
            n: 0,
            hz: [f64::NAN; 6],
        }
    }
}

impl Frequencies {
    /// The lowest frequency `f_1` (NaN when there is none).
    pub fn f1(&self) -> f64 {
        self.hz[0]
    }
    /// The `n` frequencies (empty when there are none).
    pub fn as_slice(&self) -> &[f64] {
        &self.hz[..self.n]
    }
}

/// The eigenvalues of the symmetric M × M matrix `a` (M = 2, 3 or 6), ascending.
fn sym_eigenvalues<const M: usize>(a: &SMatrix<f64, M, M>) -> [f64; M] {
    let mut out = [f64::NAN; M];
    match M {
        2 => {
            let e = Matrix2::from_fn(|i, j| a[(i, j)]).symmetric_eigenvalues();
            out.copy_from_slice(&e.as_slice()[..M]);
        }
        3 => {
            let e = Matrix3::from_fn(|i, j| a[(i, j)]).symmetric_eigenvalues();
            out.copy_from_slice(&e.as_slice()[..M]);
        }
        6 => {
            let e = Matrix6::from_fn(|i, j| a[(i, j)]).symmetric_eigenvalues();
            out.copy_from_slice(&e.as_slice()[..M]);
        }
        _ => unreachable!("frequencies for M = 2, 3, 6 only"),
    }
    out.sort_unstable_by(f64::total_cmp);
    out
}

/// The natural frequencies (Hz, ascending) of `K_s v = ω² M v` with `K_s = ½(K + Kᵀ)`
/// (MODEL-DYNAMICS §2): Cholesky `M = L Lᵀ`, then the eigenvalues of `L⁻¹ K_s L⁻ᵀ`.
/// `None` when M is not positive definite; a frequency is NaN where `ω² < 0`.
pub fn natural_frequencies<const M: usize>(
    k: &SMatrix<f64, M, M>,
    m: &SMatrix<f64, M, M>,
) -> Option<[f64; M]> {
    let ks = (k + k.transpose()) * 0.5;
    let l = m.cholesky()?.unpack();
    // X = L⁻¹ K_s, then A = L⁻¹ Xᵀ = L⁻¹ K_s L⁻ᵀ (K_s symmetric).
    let x = l.solve_lower_triangular(&ks)?;
    let a = l.solve_lower_triangular(&x.transpose())?;
    let a = (a + a.transpose()) * 0.5;
    let w2 = sym_eigenvalues::<M>(&a);
    Some(w2.map(|w| {
        if w >= 0.0 {
            w.sqrt() / (2.0 * PI)
        } else {
            f64::NAN
        }
    }))
}

/// Checks a symmetric inertia tensor: finite entries and positive definite.
fn check_inertia(i: &Matrix3<f64>, size: usize) -> Result<(), ModelError> {
    for v in i.iter() {
        if !v.is_finite() {
            return Err(ModelError::NotFinite {
                field: "platform.inertia".into(),
                value: *v,
            });
        }
    }
    let block = i.view((3 - size, 3 - size), (size, size)).clone_owned();
    if block.cholesky().is_none() {
        return Err(ModelError::InertiaNotPd);
    }
    Ok(())
}

/// Writes `M` of a pose into the top-left of `out`: the platform's `m I` (and rotational
/// block `rot_block`), plus `(μ l / 3) J_iᵀ J_i` of every active cable.
fn add_cable_mass<const M: usize>(out: &mut SMatrix<f64, M, M>, mu: f64, l: f64, row: &[f64; M]) {
    let c = mu * l / 3.0;
    for p in 0..M {
        for q in 0..M {
            out[(p, q)] += c * row[p] * row[q];
        }
    }
}

impl<const D: usize> Robot<D>
where
    Dim<D>: Space,
{
    /// The platform's inertia about its centre of mass (the platform point), platform
    /// frame: `[I_zz]` for 1R2T, `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` for 3R3T (kg·m²);
    /// point masses take none. Refused unless symmetric positive definite and of the
    /// kind's length.
    pub fn with_inertia(&self, inertia: &[f64]) -> Result<Robot<D>, ModelError> {
        let kind = self.kind.as_str();
        let want = match self.kind.dof() {
            3 if D == 2 => 1,
            6 => 6,
            _ => 0,
        };
        if inertia.len() != want {
            return Err(ModelError::InertiaLength {
                kind,
                want,
                got: inertia.len(),
            });
        }
        if want == 0 {
            return Ok(*self);
        }
        let m = if want == 1 {
            let mut m = Matrix3::zeros();
            m[(2, 2)] = inertia[0];
            check_inertia(&m, 1)?;
            m
        } else {
            let [xx, yy, zz, xy, xz, yz] = [0, 1, 2, 3, 4, 5].map(|i| inertia[i]);
            let m = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
            check_inertia(&m, 3)?;
            m
        };
        let mut r = *self;
        r.dynamics.inertia = Some(m);
        Ok(r)
    }

    /// Cable mass per length `mu` (kg/m, one per intact cable): Ernst's sag on the
    /// cables with `sag[i]`, Rayleigh's cable-mass term in M on all when `rayleigh`.
    pub fn with_cable_mass(
        &self,
        mu: &[f64],
        sag: &[bool],
        rayleigh: bool,
    ) -> Result<Robot<D>, ModelError> {
        if mu.len() != self.n_def || sag.len() != self.n_def {
            return Err(ModelError::CableCount {
                field: "mass_per_length",
                want: self.n_def,
                got: mu.len().min(sag.len()),
            });
        }
        let mut r = *self;
        for (i, (&m, &s)) in mu.iter().zip(sag).enumerate() {
            let field = || format!("cable {}: mass_per_length", i + 1);
            if !m.is_finite() {
                return Err(ModelError::NotFinite {
                    field: field(),
                    value: m,
                });
            }
            if m < 0.0 {
                return Err(ModelError::Negative {
                    field: field(),
                    value: m,
                });
            }
            r.dynamics.sag_mu[i] = if s { m } else { 0.0 };
            r.dynamics.mass_mu[i] = if rayleigh { m } else { 0.0 };
        }
        for j in 0..r.n.min(MAX_CABLES) {
            r.dynamics.sag_ea[r.orig[j] % MAX_CABLES] = r.cable[j].ea;
        }
        r.dynamics.sag = r.dynamics.sag_mu.iter().any(|&m| m > 0.0);
        Ok(r)
    }

    /// Some cable's stiffness is sag-corrected (the lane kernels do not take such robots).
    pub fn sags(&self) -> bool {
        self.dynamics.sag
    }

    /// The platform inertia in the platform frame, if given.
    pub fn inertia(&self) -> Option<Matrix3<f64>> {
        self.dynamics.inertia
    }
}

impl Robot<2> {
    /// The robot in `plane`: in a horizontal plane the weight acts out of the plane (no
    /// in-plane load), the mass still moves and the cables sag across their whole chord.
    pub fn in_plane(&self, plane: Plane) -> Robot {
        let mut r = *self;
        r.dynamics.plane = plane;
        r.set_load();
        r
    }
    pub fn plane(&self) -> Plane {
        self.dynamics.plane
    }
}

/// Applies Ernst's correction to the planar geometry's cable stiffness at tensions `tau`
/// (kernel slots; `slot` maps them to intact cables). Vertical plane: span `|Δx|`, rise
/// `−Δy`; horizontal: span `l`, `τ̄ = τ`.
pub(crate) fn sag_planar(
    r: &Robot<2>,
    geo: &mut Geometry,
    slot: &[usize; MAX_CABLES],
    tau: &[f64; MAX_CABLES],
) {
    let dy = &r.dynamics;
    let horizontal = dy.plane == Plane::Horizontal;
    for s in 0..geo.n.min(MAX_CABLES) {
        let i = slot[s] % MAX_CABLES;
        let mu = dy.sag_mu[i];
        if mu == 0.0 {
            continue;
        }
        let l = geo.l[s];
        let (span, tau_mid) = if horizontal {
            (l, tau[s])
        } else {
            let rise = -geo.j[s][1] * l;
            (
                (geo.j[s][0] * l).abs(),
                mid_span_tension(tau[s], mu, r.g, rise),
            )
        };
        geo.k[s] = ernst_stiffness(geo.k[s], dy.sag_ea[i], mu, r.g, span, tau_mid);
    }
}

/// As [`sag_planar`] for the spatial geometry: span the chord's horizontal projection,
/// rise `−Δz`.
pub(crate) fn sag_spatial<const M: usize>(
    r: &Robot<3>,
    geo: &mut SpatialGeometry<M>,
    slot: &[usize; MAX_CABLES],
    tau: &[f64; MAX_CABLES],
) {
    let dy = &r.dynamics;
    for s in 0..geo.n.min(MAX_CABLES) {
        let i = slot[s] % MAX_CABLES;
        let mu = dy.sag_mu[i];
        if mu == 0.0 {
            continue;
        }
        let (u, l) = (&geo.u[s], geo.l[s]);
        let span = (u[0] * u[0] + u[1] * u[1]).sqrt() * l;
        let tau_mid = mid_span_tension(tau[s], mu, r.g, -u[2] * l);
        geo.k[s] = ernst_stiffness(geo.k[s], dy.sag_ea[i], mu, r.g, span, tau_mid);
    }
}

impl Oriented<2> {
    /// The mass matrix at `(x, y)` (MODEL-DYNAMICS §1) in the top-left M × M of a 3 × 3:
    /// `diag(m, m[, I_zz])` plus the Rayleigh term of every active cable.
    pub fn mass_matrix(&self, x: f64, y: f64) -> Matrix3<f64> {
        match self.robot.kind {
            Kind::T2 => {
                let m = self.mass_matrix_m::<2>(x, y);
                Matrix3::from_fn(|p, q| if p < 2 && q < 2 { m[(p, q)] } else { 0.0 })
            }
            Kind::R1T2 => self.mass_matrix_m::<3>(x, y),
        }
    }

    fn mass_matrix_m<const M: usize>(&self, x: f64, y: f64) -> SMatrix<f64, M, M> {
        let r = &self.robot;
        let mut out = SMatrix::<f64, M, M>::zeros();
        out[(0, 0)] = r.mass;
        out[(1, 1)] = r.mass;
        if M == 3 {
            out[(2, 2)] = r.dynamics.inertia.map_or(0.0, |i| i[(2, 2)]);
        }
        for i in 0..r.n.min(MAX_CABLES) {
            let mu = r.dynamics.mass_mu[r.orig[i] % MAX_CABLES];
            if mu == 0.0 {
                continue;
            }
            let (b, a) = (self.b[i], r.anchor[i]);
            let (dx, dy) = (x + b[0] - a[0], y + b[1] - a[1]);
            let l = (dx * dx + dy * dy).sqrt();
            if l <= 0.0 || jam_state(r.jam, i, l) == JamState::Slack {
                continue;
            }
            let (ux, uy) = (dx / l, dy / l);
            let full = [ux, uy, b[0] * uy - b[1] * ux];
            let row: [f64; M] = std::array::from_fn(|p| full[p]);
            add_cable_mass(&mut out, mu, l, &row);
        }
        out
    }

    /// The natural frequencies at `(x, y)` of a pose result `out` of this robot (NaN
    /// unless it is a map pose, `Status::Feasible`).
    pub fn frequencies(&self, x: f64, y: f64, out: &PoseResult) -> Frequencies {
        if out.status != Status::Feasible {
            return Frequencies::default();
        }
        match self.robot.kind {
            Kind::T2 => {
                let k = SMatrix::<f64, 2, 2>::from_fn(|p, q| out.k[(p, q)]);
                pack(natural_frequencies(&k, &self.mass_matrix_m::<2>(x, y)))
            }
            Kind::R1T2 => pack(natural_frequencies(&out.k, &self.mass_matrix_m::<3>(x, y))),
        }
    }
}

impl Oriented<3> {
    /// The mass matrix at `p` (MODEL-DYNAMICS §1) in the top-left M × M of a 6 × 6:
    /// `m I` (3T), `[[m I, 0], [0, R I_c Rᵀ]]` (3R3T), plus the Rayleigh term.
    pub fn mass_matrix(&self, p: [f64; 3]) -> Matrix6<f64> {
        match self.robot.kind {
            SpatialKind::T3 => {
                let m = self.mass_matrix_m::<3>(p);
                Matrix6::from_fn(|a, b| if a < 3 && b < 3 { m[(a, b)] } else { 0.0 })
            }
            SpatialKind::R3T3 => self.mass_matrix_m::<6>(p),
        }
    }

    fn mass_matrix_m<const M: usize>(&self, p: [f64; 3]) -> SMatrix<f64, M, M> {
        let r = &self.robot;
        let mut out = SMatrix::<f64, M, M>::zeros();
        for a in 0..3 {
            out[(a, a)] = r.mass;
        }
        if M == 6
            && let Some(ic) = r.dynamics.inertia
        {
            let rot = self.rotation();
            let w = rot * ic * rot.transpose();
            for a in 0..3 {
                for b in 0..3 {
                    out[(3 + a, 3 + b)] = w[(a, b)];
                }
            }
        }
        if r.dynamics.mass_mu.iter().all(|&m| m == 0.0) {
            return out;
        }
        let mut geo = SpatialGeometry::<M>::empty();
        let mut slot = [0usize; MAX_CABLES];
        let (mut lengths, mut tau) = ([0.0; MAX_CABLES], [0.0; MAX_CABLES]);
        self.geometry(p, &mut geo, &mut slot, &mut lengths, &mut tau);
        for s in 0..geo.n.min(MAX_CABLES) {
            let mu = r.dynamics.mass_mu[slot[s] % MAX_CABLES];
            if mu != 0.0 {
                add_cable_mass(&mut out, mu, geo.l[s], &geo.j[s]);
            }
        }
        out
    }

    /// The natural frequencies at `p` of a pose result `out` of this robot (NaN unless
    /// it is a map pose, `Status::Feasible`).
    pub fn frequencies(&self, p: [f64; 3], out: &SpatialPoseResult) -> Frequencies {
        if out.status != Status::Feasible {
            return Frequencies::default();
        }
        match self.robot.kind {
            SpatialKind::T3 => {
                let k = SMatrix::<f64, 3, 3>::from_fn(|a, b| out.k[(a, b)]);
                pack(natural_frequencies(&k, &self.mass_matrix_m::<3>(p)))
            }
            SpatialKind::R3T3 => pack(natural_frequencies(&out.k, &self.mass_matrix_m::<6>(p))),
        }
    }
}

/// M frequencies as [`Frequencies`] (none when M was not positive definite).
fn pack<const M: usize>(f: Option<[f64; M]>) -> Frequencies {
    let mut out = Frequencies::default();
    if let Some(f) = f {
        out.n = M;
        out.hz[..M].copy_from_slice(&f);
    }
    out
}
