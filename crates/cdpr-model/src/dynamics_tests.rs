//! Tests of MODEL-DYNAMICS: the golden cases (mass matrix, sag-corrected K, frequencies),
//! Ernst against the exact elastic catenary solved here, frequencies against a second
//! eigen route and Rayleigh quotients at random poses, and the properties of §1–3.
use super::*;
use nalgebra::{DMatrix, Matrix3, Matrix6};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

const DEG: f64 = std::f64::consts::PI / 180.0;
const GOLDEN: &str = include_str!("../../../tests/golden/dynamics_poses.json");
const G: f64 = 9.81;

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(f64s).collect()
}

/// `max|got − want| ≤ tol · max|want|` (the golden file's rule).
fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
    assert!(
        err <= tol * scale,
        "{what}: max error {err:e} > {tol:e} × {scale:e}\n got  {got:?}\n want {want:?}"
    );
}

fn cable_of(c: &Value) -> Cable {
    let num = |k: &str| c[k].as_f64().unwrap();
    if c.get("diameter").is_some() {
        Cable::from_diameter(
            num("E"),
            num("diameter"),
            num("lc"),
            num("tau_min"),
            num("tau_max"),
        )
    } else {
        Cable {
            ea: num("EA"),
            lc: num("lc"),
            tau_min: num("tau_min"),
            tau_max: num("tau_max"),
        }
    }
}

/// The golden case's inertia as the spec gives it: `[I_zz]` or the six numbers.
fn inertia_of(case: &Value) -> Vec<f64> {
    match &case["inertia"] {
        Value::Null => vec![],
        Value::Number(n) => vec![n.as_f64().unwrap()],
        v => {
            let m = mat(v);
            vec![m[0][0], m[1][1], m[2][2], m[0][1], m[0][2], m[1][2]]
        }
    }
}

/// The cable-mass settings of a case: μ per cable, sag flags, the Rayleigh term.
fn cable_mass_of(case: &Value, n: usize) -> (Vec<f64>, Vec<bool>, bool) {
    let mu = case["mass_per_length"].as_f64().unwrap_or(0.0);
    let sag = case["sag"].as_str().unwrap() == "ernst";
    (
        vec![mu; n],
        vec![sag; n],
        case["cable_mass"].as_bool().unwrap(),
    )
}

/// A golden case's robot, pose evaluation, mass matrix and frequencies, as flat vectors:
/// `(tau, K (M × M), mass matrix, frequencies, lengths, the active cables' k_i)`.
struct Evaluated {
    tau: Vec<f64>,
    k: Vec<f64>,
    mass: Vec<f64>,
    freq: Vec<f64>,
    lengths: Vec<f64>,
    status: Status,
}

fn opts() -> Options {
    Options {
        policy: TensionPolicy::Centroid,
        stiffness: StiffnessForm::Complete,
    }
}

fn planar_case(case: &Value) -> (Oriented, [f64; 2]) {
    let kind = match case["kind"].as_str().unwrap() {
        "2t" => Kind::T2,
        _ => Kind::R1T2,
    };
    let anchors = mat(&case["anchors"]);
    let attach = if case["attach"].is_null() {
        vec![vec![0.0, 0.0]; anchors.len()]
    } else {
        mat(&case["attach"])
    };
    let cable = cable_of(&case["cable"]);
    let cables: Vec<CableDef> = anchors
        .iter()
        .zip(&attach)
        .map(|(a, b)| CableDef {
            anchor: [a[0], a[1]],
            attach: [b[0], b[1]],
            cable,
        })
        .collect();
    let def = RobotDef {
        kind,
        cables,
        mass: case["mass"].as_f64().unwrap(),
        g: case["g"].as_f64().unwrap(),
        wrench: [0.0; 3],
    };
    let plane = match case["plane"].as_str().unwrap() {
        "horizontal" => Plane::Horizontal,
        _ => Plane::Vertical,
    };
    let n = def.cables.len();
    let (mu, sag, rayleigh) = cable_mass_of(case, n);
    let robot = Robot::new(&def)
        .unwrap()
        .with_inertia(&inertia_of(case))
        .unwrap()
        .with_cable_mass(&mu, &sag, rayleigh)
        .unwrap()
        .in_plane(plane);
    let phi = case["orient"].as_f64().unwrap_or(0.0) * DEG;
    let p = f64s(&case["pose"]);
    (robot.at_phi(phi), [p[0], p[1]])
}

fn spatial_case(case: &Value) -> (SpatialOriented, [f64; 3]) {
    let kind = match case["kind"].as_str().unwrap() {
        "3t" => SpatialKind::T3,
        _ => SpatialKind::R3T3,
    };
    let anchors = mat(&case["anchors"]);
    let attach = if case["attach"].is_null() {
        vec![vec![0.0; 3]; anchors.len()]
    } else {
        mat(&case["attach"])
    };
    let cable = cable_of(&case["cable"]);
    let cables: Vec<SpatialCableDef> = anchors
        .iter()
        .zip(&attach)
        .map(|(a, b)| SpatialCableDef {
            anchor: [a[0], a[1], a[2]],
            attach: [b[0], b[1], b[2]],
            cable,
        })
        .collect();
    let def = SpatialRobotDef {
        kind,
        cables,
        mass: case["mass"].as_f64().unwrap(),
        g: case["g"].as_f64().unwrap(),
        wrench: [0.0; 6],
    };
    let n = def.cables.len();
    let (mu, sag, rayleigh) = cable_mass_of(case, n);
    let robot = SpatialRobot::new(&def)
        .unwrap()
        .with_inertia(&inertia_of(case))
        .unwrap()
        .with_cable_mass(&mu, &sag, rayleigh)
        .unwrap();
    let o = if case["orient"].is_null() {
        vec![0.0; 3]
    } else {
        f64s(&case["orient"])
    };
    let p = f64s(&case["pose"]);
    (
        robot.at_rpy(o[0] * DEG, o[1] * DEG, o[2] * DEG),
        [p[0], p[1], p[2]],
    )
}

fn flat<const R: usize>(m: &nalgebra::SMatrix<f64, R, R>, n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|p| (0..n).map(move |q| m[(p, q)]))
        .collect()
}

fn evaluate_case(case: &Value) -> Evaluated {
    let n = mat(&case["anchors"]).len();
    match case["kind"].as_str().unwrap() {
        "2t" | "1r2t" => {
            let (o, [x, y]) = planar_case(case);
            let m = o.robot().kind().dof();
            let mut out = PoseResult::default();
            o.evaluate(x, y, &opts(), &mut out);
            let f = o.frequencies(x, y, &out);
            Evaluated {
                tau: out.tau[..n].to_vec(),
                k: flat(&out.k, m),
                mass: flat(&o.mass_matrix(x, y), m),
                freq: f.as_slice().to_vec(),
                lengths: out.lengths[..n].to_vec(),
                status: out.status,
            }
        }
        _ => {
            let (o, p) = spatial_case(case);
            let m = o.robot().kind().dof();
            let mut out = SpatialPoseResult::default();
            o.evaluate(p[0], p[1], p[2], &opts(), &mut out);
            let f = o.frequencies(p, &out);
            Evaluated {
                tau: out.tau[..n].to_vec(),
                k: flat(&out.k, m),
                mass: flat(&o.mass_matrix(p), m),
                freq: f.as_slice().to_vec(),
                lengths: out.lengths[..n].to_vec(),
                status: out.status,
            }
        }
    }
}

/// Each cable's span across gravity and its anchor's rise above the platform end, from
/// the golden geometry (MODEL-DYNAMICS §3), written out here independently of the kernel.
fn span_rise(case: &Value, i: usize, lengths: &[f64]) -> (f64, f64) {
    let a = &mat(&case["anchors"])[i];
    let p = f64s(&case["pose"]);
    let spatial = a.len() == 3;
    let b = if case["attach"].is_null() {
        vec![0.0; a.len()]
    } else {
        let b = &mat(&case["attach"])[i];
        if spatial {
            let o = if case["orient"].is_null() {
                vec![0.0; 3]
            } else {
                f64s(&case["orient"])
            };
            let r = spatial::rotation(o[0] * DEG, o[1] * DEG, o[2] * DEG);
            let v = r * nalgebra::Vector3::new(b[0], b[1], b[2]);
            vec![v[0], v[1], v[2]]
        } else {
            let (s, c) = (case["orient"].as_f64().unwrap() * DEG).sin_cos();
            vec![c * b[0] - s * b[1], s * b[0] + c * b[1]]
        }
    };
    let d: Vec<f64> = (0..a.len()).map(|k| p[k] + b[k] - a[k]).collect();
    if spatial {
        (d[0].hypot(d[1]), -d[2])
    } else if case["plane"].as_str() == Some("horizontal") {
        (lengths[i], 0.0)
    } else {
        (d[0].abs(), -d[1])
    }
}

/// Every case of `tests/golden/dynamics_poses.json` at its tolerance (1e-9 relative to
/// the largest entry for tau, K, the mass matrix and the frequencies; the spans and the
/// sag-corrected k_i checked through Ernst's formula on this test's own geometry).
#[test]
fn golden_dynamics_poses() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 12);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let e = evaluate_case(case);
        assert_eq!(e.status, Status::Feasible, "{name}");
        assert_close(&format!("{name}: tau"), &e.tau, &f64s(&case["tau"]), 1e-9);
        let kg: Vec<f64> = mat(&case["K"]).concat();
        assert_close(&format!("{name}: K"), &e.k, &kg, 1e-9);
        let mg: Vec<f64> = mat(&case["mass_matrix"]).concat();
        assert_close(&format!("{name}: mass matrix"), &e.mass, &mg, 1e-9);
        let fg = f64s(&case["frequencies_hz"]);
        assert_close(&format!("{name}: frequencies"), &e.freq, &fg, 1e-9);
        assert_eq!(
            e.freq[0],
            e.freq.iter().cloned().fold(f64::INFINITY, f64::min)
        );
        let cable = cable_of(&case["cable"]);
        let mu = case["mass_per_length"].as_f64().unwrap_or(0.0);
        let sag = case["sag"].as_str() == Some("ernst");
        let (spans, stiff) = (f64s(&case["span"]), f64s(&case["cable_stiffness"]));
        for i in 0..e.tau.len() {
            let (span, rise) = span_rise(case, i, &e.lengths);
            assert!(
                (span - spans[i]).abs() <= 1e-9 * spans[i],
                "{name}: span {i}"
            );
            let k = cable.ea / (e.lengths[i] + cable.lc);
            let want = if sag {
                let tau_mid = if case["plane"].as_str() == Some("horizontal") {
                    e.tau[i]
                } else {
                    e.tau[i] + 0.5 * mu * G * rise
                };
                k / (1.0 + (mu * G * span).powi(2) * cable.ea / (12.0 * tau_mid.powi(3)))
            } else {
                k
            };
            assert!((want - stiff[i]).abs() <= 1e-9 * stiff[i], "{name}: k_{i}");
            let tau_mid = mid_span_tension(e.tau[i], mu, G, rise);
            if sag && case["plane"].as_str() != Some("horizontal") {
                let got = ernst_stiffness(k, cable.ea, mu, G, span, tau_mid);
                assert!(
                    (got - stiff[i]).abs() <= 1e-9 * stiff[i],
                    "{name}: ernst {i}"
                );
            }
        }
        if name == "2t_square4_analytic" {
            // K = (2/l)(EA + τ) I, f = √(K/m)/(2π): 18.936 Hz twice.
            let l = 2f64.sqrt();
            let k = 2.0 / l * (1e5 + 100.0);
            let f = (k / 10.0).sqrt() / (2.0 * std::f64::consts::PI);
            assert!((f - 18.936).abs() < 5e-4, "analytic {f}");
            for got in &e.freq {
                assert!((got - f).abs() <= 1e-9 * f, "analytic: {got} vs {f}");
            }
        }
    }
}

/// The exact elastic catenary (Irvine) of one cable: unstretched length L₀ and the
/// platform end's force components (H, V) for span `s`, drop `h` (anchor above the
/// platform end) and platform-end tension `t`, by Newton on the two end conditions and
/// `√(H² + V²) = t`; then its chord stiffness `uᵀ F⁻¹ u` with `F = ∂(x, z)/∂(H, V)` at
/// fixed L₀ (analytic derivatives).
fn catenary_chord_stiffness(s: f64, h: f64, ea: f64, w: f64, t: f64) -> f64 {
    // End position from the platform end, Lagrangian coordinate over L₀.
    let ends = |hh: f64, v: f64, l0: f64| {
        let (a, b) = (v / hh, (v + w * l0) / hh);
        let x = hh * l0 / ea + hh / w * (b.asinh() - a.asinh());
        let z = w * l0 * l0 / (2.0 * ea)
            + v * l0 / ea
            + hh / w * ((1.0 + b * b).sqrt() - (1.0 + a * a).sqrt());
        (x, z)
    };
    // ∂(x, z)/∂(H, V, L₀).
    let jac = |hh: f64, v: f64, l0: f64| {
        let (a, b) = (v / hh, (v + w * l0) / hh);
        let (ra, rb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
        let xh = l0 / ea + (b.asinh() - a.asinh()) / w - (b / rb - a / ra) / w;
        let xv = (1.0 / rb - 1.0 / ra) / w;
        let zv = l0 / ea + (b / rb - a / ra) / w;
        let xl = hh / ea + 1.0 / rb;
        let zl = w * l0 / ea + v / ea + b / rb;
        [[xh, xv, xl], [xv, zv, zl]]
    };
    let chord = s.hypot(h);
    let (mut hh, mut v, mut l0) = (t * s / chord, t * h / chord, chord);
    for _ in 0..100 {
        let (x, z) = ends(hh, v, l0);
        let f = [x - s, z - h, hh.hypot(v) - t];
        let j = jac(hh, v, l0);
        let tn = hh.hypot(v);
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[
                j[0][0],
                j[0][1],
                j[0][2],
                j[1][0],
                j[1][1],
                j[1][2],
                hh / tn,
                v / tn,
                0.0,
            ],
        );
        let d = a
            .lu()
            .solve(&nalgebra::DVector::from_vec(vec![-f[0], -f[1], -f[2]]))
            .unwrap();
        hh += d[0];
        v += d[1];
        l0 += d[2];
        if d.amax() < 1e-14 * chord {
            break;
        }
    }
    let (x, z) = ends(hh, v, l0);
    assert!((x - s).abs() < 1e-10 * chord && (z - h).abs() < 1e-10 * chord);
    let j = jac(hh, v, l0);
    let f = Matrix2::new(j[0][0], j[0][1], j[1][0], j[1][1]);
    let k = f.try_inverse().unwrap();
    let u = nalgebra::Vector2::new(s / chord, h / chord);
    (u.transpose() * k * u)[0]
}

use nalgebra::Matrix2;

/// The `catenary` table: Ernst's stiffness at the mid-span tension within 0.5 % of the
/// exact elastic catenary solved in this test (which itself matches the table's
/// `k_catenary_exact` to 1e-4), and the table's `k_ernst` to 1e-9.
#[test]
fn ernst_within_half_a_percent_of_the_catenary() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let rows = doc["catenary"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for c in rows {
        let num = |k: &str| c[k].as_f64().unwrap();
        let (s, h) = (num("horizontal_span"), -num("vertical_rise_from_anchor"));
        let (ea, mu, t) = (num("EA"), num("mass_per_length"), num("tau_platform"));
        let chord = s.hypot(h);
        let k = ea / chord;
        assert!((k - num("k_straight")).abs() <= 1e-12 * k);
        let ernst = ernst_stiffness(k, ea, mu, G, s, mid_span_tension(t, mu, G, h));
        assert!((ernst - num("k_ernst")).abs() <= 1e-9 * ernst, "{ernst}");
        let exact = catenary_chord_stiffness(s, h, ea, mu * G, t);
        let golden = num("k_catenary_exact");
        // (5 of 6 rows agree to 1e-6; the 3 m, EA = 1e6 N row to 2.3e-5.)
        assert!(
            (exact - golden).abs() <= 1e-4 * golden,
            "{exact} vs {golden}"
        );
        let rel = ernst / exact - 1.0;
        assert!(
            rel.abs() <= 5e-3,
            "Ernst {ernst} vs catenary {exact}: {rel:e}"
        );
    }
}

/// The golden case `name`.
fn golden_case(name: &str) -> Value {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    doc["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap()
        .clone()
}

/// Frequencies by a second route: `M^{-1/2}` from M's own eigen decomposition, the
/// eigenvalues of `M^{-1/2} K_s M^{-1/2}` (dynamic matrices), and each eigenvector's
/// Rayleigh quotient `vᵀK_s v / vᵀM v = ω²` with `v = M^{-1/2} w`.
fn check_other_route(what: &str, k: &DMatrix<f64>, m: &DMatrix<f64>, got: &[f64]) {
    let n = k.nrows();
    let ks = (k + k.transpose()) * 0.5;
    let em = m.clone().symmetric_eigen();
    let mut d = DMatrix::zeros(n, n);
    for i in 0..n {
        assert!(em.eigenvalues[i] > 0.0, "{what}: M not positive definite");
        d[(i, i)] = 1.0 / em.eigenvalues[i].sqrt();
    }
    let mh = &em.eigenvectors * d * em.eigenvectors.transpose();
    let a = &mh * &ks * &mh;
    let ea = ((&a + a.transpose()) * 0.5).symmetric_eigen();
    let mut pairs: Vec<(f64, nalgebra::DVector<f64>)> = (0..n)
        .map(|i| (ea.eigenvalues[i], ea.eigenvectors.column(i).into_owned()))
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let two_pi = 2.0 * std::f64::consts::PI;
    let want: Vec<f64> = pairs.iter().map(|p| p.0.sqrt() / two_pi).collect();
    assert_close(&format!("{what}: frequencies"), got, &want, 1e-9);
    let w2max = pairs.last().unwrap().0;
    for (j, (w2, w)) in pairs.iter().enumerate() {
        let v = &mh * w;
        let q = (v.transpose() * &ks * &v)[0] / (v.transpose() * m * &v)[0];
        assert!(
            (q - w2).abs() <= 1e-9 * w2max,
            "{what}: Rayleigh quotient {j}"
        );
        let f = got[j] * two_pi;
        assert!(
            (q - f * f).abs() <= 1e-9 * w2max,
            "{what}: ω²_{j} vs quotient"
        );
    }
}

fn dmat<const R: usize>(m: &nalgebra::SMatrix<f64, R, R>, n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |p, q| m[(p, q)])
}

/// ≥ 100 random feasible poses per kind (each golden robot, with sag and cable mass where
/// its case has them, random orientations): frequencies against [`check_other_route`].
#[test]
fn frequencies_match_a_second_route_at_random_poses() {
    let mut rng = StdRng::seed_from_u64(19);
    for name in [
        "2t_tri3_gravity",
        "2t_tri3_vertical_sag",
        "1r2t_rect_b",
        "1r2t_rect_b_horizontal_sag",
    ] {
        let case = golden_case(name);
        let (o0, _) = planar_case(&case);
        let rot = o0.robot().kind() == Kind::R1T2;
        let mut found = 0;
        for _ in 0..20_000 {
            let phi = if rot {
                rng.random_range(-20.0..20.0) * DEG
            } else {
                0.0
            };
            let o = o0.robot().at_phi(phi);
            let (x, y) = (rng.random_range(-0.8..0.8), rng.random_range(-0.6..0.6));
            let mut out = PoseResult::default();
            o.evaluate(x, y, &opts(), &mut out);
            if out.status != Status::Feasible {
                continue;
            }
            let f = o.frequencies(x, y, &out);
            let m = o.robot().kind().dof();
            let what = format!("{name} at ({x}, {y}, {phi})");
            check_other_route(
                &what,
                &dmat(&out.k, m),
                &dmat(&o.mass_matrix(x, y), m),
                f.as_slice(),
            );
            found += 1;
            if found == 100 {
                break;
            }
        }
        assert_eq!(found, 100, "{name}: feasible poses");
    }
    for name in [
        "3t_crane4",
        "3t_crane4_cable_mass",
        "3r3t_ipanema1",
        "3r3t_cogiro_sag_cable_mass",
    ] {
        let case = golden_case(name);
        let (o0, p0) = spatial_case(&case);
        let rot = o0.robot().kind() == SpatialKind::R3T3;
        let scale = if name.contains("cogiro") { 3.0 } else { 0.6 };
        let mut found = 0;
        for _ in 0..20_000 {
            let o = if rot {
                let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-10.0..10.0) * DEG);
                o0.robot().at_rpy(a[0], a[1], a[2])
            } else {
                o0
            };
            let p: [f64; 3] = std::array::from_fn(|k| p0[k] + scale * rng.random_range(-1.0..1.0));
            let mut out = SpatialPoseResult::default();
            o.evaluate(p[0], p[1], p[2], &opts(), &mut out);
            if out.status != Status::Feasible {
                continue;
            }
            let f = o.frequencies(p, &out);
            let m = o.robot().kind().dof();
            let what = format!("{name} at {p:?}");
            check_other_route(
                &what,
                &dmat(&out.k, m),
                &dmat(&o.mass_matrix(p), m),
                f.as_slice(),
            );
            found += 1;
            if found == 100 {
                break;
            }
        }
        assert_eq!(found, 100, "{name}: feasible poses");
    }
}

/// Scaling the mass (and inertia) by s scales every frequency by 1/√s, rel 1e-12: g = 0,
/// so the tensions and K do not depend on the mass.
#[test]
fn mass_times_s_scales_frequencies_by_one_over_root_s() {
    let mut case = golden_case("3r3t_ipanema1");
    case["g"] = 0.0.into();
    let (o, p) = spatial_case(&case);
    let mut out = SpatialPoseResult::default();
    o.evaluate(p[0], p[1], p[2], &opts(), &mut out);
    let f = o.frequencies(p, &out);
    for s in [0.25, 3.0, 40.0] {
        let mut c2 = case.clone();
        c2["mass"] = (25.0 * s).into();
        let i = mat(&case["inertia"]);
        c2["inertia"] = serde_json::json!(
            i.iter()
                .map(|r| r.iter().map(|v| v * s).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        );
        let (o2, _) = spatial_case(&c2);
        let mut out2 = SpatialPoseResult::default();
        o2.evaluate(p[0], p[1], p[2], &opts(), &mut out2);
        assert_eq!(out2.k, out.k, "K does not depend on the mass at g = 0");
        let f2 = o2.frequencies(p, &out2);
        for j in 0..6 {
            let want = f.hz[j] / s.sqrt();
            assert!((f2.hz[j] - want).abs() <= 1e-12 * want, "s = {s}, f_{j}");
        }
    }
    let (k, m) = (
        Matrix3::new(5.0, 1.0, 0.0, 1.0, 4.0, 0.5, 0.0, 0.5, 3.0),
        Matrix3::identity(),
    );
    let a = natural_frequencies(&k, &m).unwrap();
    let b = natural_frequencies(&k, &(m * 9.0)).unwrap();
    for j in 0..3 {
        assert!((b[j] - a[j] / 3.0).abs() <= 1e-14 * a[j]);
    }
}

/// Sag off (μ given, sag none), μ = 0 or μ → 0 (1e-30 kg/m) leave K, C, the indices and
/// the tensions bit-identical to the robot without dynamics, at random poses of every
/// kind; the lane kernel takes the robot only without sag.
#[test]
fn sag_off_or_vanishing_mu_leaves_k_bit_identical() {
    let mut rng = StdRng::seed_from_u64(7);
    for name in ["2t_tri3_gravity", "1r2t_rect_b"] {
        let (o, _) = planar_case(&golden_case(name));
        let r = *o.robot();
        let n = r.n_cables();
        let variants = [
            r.with_cable_mass(&vec![0.05; n], &vec![false; n], false)
                .unwrap(),
            r.with_cable_mass(&vec![0.0; n], &vec![true; n], false)
                .unwrap(),
            r.with_cable_mass(&vec![1e-30; n], &vec![true; n], false)
                .unwrap(),
            r.with_cable_mass(&vec![0.05; n], &vec![false; n], true)
                .unwrap(),
        ];
        assert!(!variants[0].sags() && !variants[1].sags() && variants[2].sags());
        for _ in 0..300 {
            let (x, y) = (rng.random_range(-0.8..0.8), rng.random_range(-0.6..0.6));
            let want = r.evaluate([x, y, 0.1], &opts());
            for v in &variants {
                let got = v.evaluate([x, y, 0.1], &opts());
                assert_eq!(format!("{got:?}"), format!("{want:?}"), "{name}");
            }
        }
    }
    for name in ["3t_crane4", "3r3t_ipanema1"] {
        let (o, p0) = spatial_case(&golden_case(name));
        let r = *o.robot();
        let n = r.n_cables();
        let variants = [
            r.with_cable_mass(&vec![0.05; n], &vec![false; n], false)
                .unwrap(),
            r.with_cable_mass(&vec![0.0; n], &vec![true; n], false)
                .unwrap(),
            r.with_cable_mass(&vec![1e-30; n], &vec![true; n], false)
                .unwrap(),
        ];
        for _ in 0..300 {
            let p: [f64; 3] = std::array::from_fn(|k| p0[k] + rng.random_range(-0.5..0.5));
            let pose = [p[0], p[1], p[2], 0.05, -0.02, 0.1];
            let want = r.evaluate(pose, &opts());
            for v in &variants {
                let got = v.evaluate(pose, &opts());
                assert_eq!(format!("{got:?}"), format!("{want:?}"), "{name}");
            }
        }
    }
    let (o, _) = planar_case(&golden_case("2t_tri3_gravity"));
    assert!(LaneKernel::new(&o, &opts()).is_some());
    let sagging = o
        .robot()
        .with_cable_mass(&[0.01; 3], &[true; 3], false)
        .unwrap();
    assert!(LaneKernel::new(&sagging.at_phi(0.0), &opts()).is_none());
}

/// The sag correction lowers k monotonically as the tension falls (strictly, from
/// 5000 N to 1 N), stays below the straight k, and tends to it at high tension (1e-9).
#[test]
fn sag_lowers_k_monotonically_as_tension_falls() {
    let (ea, mu, span, l) = (1.26e6, 0.1, 12.0, 12.04);
    let k = ea / l;
    let mut last = f64::INFINITY;
    for i in 0..5000 {
        let tau = 5000.0 - i as f64;
        let ks = ernst_stiffness(k, ea, mu, G, span, mid_span_tension(tau, mu, G, 1.0));
        assert!(ks < last && ks < k && ks > 0.0, "tau {tau}: {ks}");
        last = ks;
    }
    let high = ernst_stiffness(k, ea, mu, G, span, 1e7);
    assert!((high - k).abs() <= 1e-9 * k);
}

/// Inertia errors: wrong length per kind, not positive definite, non-finite; negative μ.
#[test]
fn inertia_and_cable_mass_errors() {
    let (o, _) = spatial_case(&golden_case("3r3t_ipanema1"));
    let r = *o.robot();
    assert!(matches!(
        r.with_inertia(&[1.0]),
        Err(ModelError::InertiaLength {
            want: 6,
            got: 1,
            ..
        })
    ));
    let not_pd = r.with_inertia(&[1.0, 1.0, 1.0, 2.0, 0.0, 0.0]).unwrap_err();
    assert_eq!(not_pd, ModelError::InertiaNotPd);
    assert!(not_pd.to_string().contains("not positive definite"));
    assert!(matches!(
        r.with_inertia(&[1.0, 1.0, f64::NAN, 0.0, 0.0, 0.0]),
        Err(ModelError::NotFinite { .. })
    ));
    let (p, _) = planar_case(&golden_case("1r2t_rect_b"));
    assert!(p.robot().with_inertia(&[0.1]).is_ok());
    assert_eq!(
        p.robot().with_inertia(&[-0.1]).unwrap_err(),
        ModelError::InertiaNotPd
    );
    let (t, _) = planar_case(&golden_case("2t_tri3_gravity"));
    let e = t.robot().with_inertia(&[0.1]).unwrap_err();
    assert!(e.to_string().contains("point-mass"), "{e}");
    let e = t
        .robot()
        .with_cable_mass(&[0.1, -1.0, 0.1], &[true; 3], false)
        .unwrap_err();
    assert!(e.to_string().contains("cable 2: mass_per_length"), "{e}");
    // A rigid body without inertia has no frequencies (M singular).
    let plain = Robot::new(&RobotDef {
        kind: Kind::R1T2,
        ..def_of(p.robot())
    })
    .unwrap()
    .at_phi(0.0);
    let mut out = PoseResult::default();
    plain.evaluate(0.0, 0.0, &opts(), &mut out);
    assert_eq!(out.status, Status::Feasible);
    assert_eq!(plain.frequencies(0.0, 0.0, &out).n, 0);
    let m = Matrix6::<f64>::identity();
    assert!(natural_frequencies(&m, &(m * -1.0)).is_none());
}

/// A planar robot's definition (its cables as modelled).
fn def_of(r: &Robot) -> RobotDef {
    RobotDef {
        kind: r.kind(),
        cables: (0..r.n_active())
            .map(|i| CableDef {
                anchor: r.anchor(i),
                attach: r.attach(i),
                cable: r.cable(i),
            })
            .collect(),
        mass: r.mass(),
        g: r.g(),
        wrench: r.wrench(),
    }
}
