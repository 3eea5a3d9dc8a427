//! Wrench-set tests: the golden cases of `tests/golden/workspace_poses.json`, λ* against
//! bisection on λ with per-vertex feasibility at random poses of every kind, and the
//! constructors' vertices and errors.
use super::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

const DEG: f64 = std::f64::consts::PI / 180.0;
const GOLDEN: &str = include_str!("../../../tests/golden/workspace_poses.json");

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(f64s).collect()
}

/// The kind's wrench names, in order.
fn names(kind: &str) -> &'static [&'static str] {
    match kind {
        "2t" => &["fx", "fy"],
        "1r2t" => &["fx", "fy", "mz"],
        "3t" => &["fx", "fy", "fz"],
        _ => &["fx", "fy", "fz", "mx", "my", "mz"],
    }
}

/// A case's set: a box (omitted components [0, 0]) or its vertex list.
fn set_of(kind: &str, spec: &Value) -> WrenchSet {
    if let Some(b) = spec.get("box") {
        let bounds: Vec<[f64; 2]> = names(kind)
            .iter()
            .map(|n| {
                b.get(*n).map_or([0.0, 0.0], |v| {
                    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
                })
            })
            .collect();
        WrenchSet::from_box(&bounds).unwrap()
    } else {
        WrenchSet::from_vertices(names(kind).len(), &rows(&spec["vertices"])).unwrap()
    }
}

/// A robot at one orientation, of any kind (the test's view of both dimensions).
enum Posed {
    Planar(Box<Oriented<2>>, [f64; 2]),
    Spatial(Box<Oriented<3>>, [f64; 3]),
}

impl Posed {
    fn capacity(&self, set: &WrenchSet) -> Option<f64> {
        match self {
            Posed::Planar(o, p) => o.capacity(p[0], p[1], set),
            Posed::Spatial(o, p) => o.capacity(*p, set),
        }
    }
    fn set_feasible(&self, set: &WrenchSet) -> bool {
        match self {
            Posed::Planar(o, p) => o.set_feasible(p[0], p[1], set),
            Posed::Spatial(o, p) => o.set_feasible(*p, set),
        }
    }
    fn vertex_feasible(&self, set: &WrenchSet, k: usize) -> bool {
        match self {
            Posed::Planar(o, p) => o.vertex_feasible(p[0], p[1], set, k),
            Posed::Spatial(o, p) => o.vertex_feasible(*p, set, k),
        }
    }
    /// The nominal wrench's tensions are feasible (status with tensions).
    fn nominal_feasible(&self) -> bool {
        let opts = Options::default();
        match self {
            Posed::Planar(o, p) => {
                let mut r = PoseResult::default();
                o.evaluate(p[0], p[1], &opts, &mut r);
                r.status.has_tensions()
            }
            Posed::Spatial(o, p) => {
                let mut r = SpatialPoseResult::default();
                o.evaluate(p[0], p[1], p[2], &opts, &mut r);
                r.status.has_tensions()
            }
        }
    }
    fn with_pose(&self, q: &[f64]) -> Posed {
        match self {
            Posed::Planar(o, _) => Posed::Planar(o.clone(), [q[0], q[1]]),
            Posed::Spatial(o, _) => Posed::Spatial(o.clone(), [q[0], q[1], q[2]]),
        }
    }
}

fn golden_posed(case: &Value) -> Posed {
    let kind = case["kind"].as_str().unwrap();
    let (lo, hi) = (
        case["tau_min"].as_f64().unwrap(),
        case["tau_max"].as_f64().unwrap(),
    );
    let cable = Cable::from_diameter(57.3e9, 0.0015, 0.3, lo, hi);
    let anchors = rows(&case["anchors"]);
    let attach = case["attach"].as_array().map(|_| rows(&case["attach"]));
    let (mass, g) = (case["mass"].as_f64().unwrap(), case["g"].as_f64().unwrap());
    let w = f64s(&case["wrench"]);
    let pose = f64s(&case["pose"]);
    let failed: Vec<usize> = case["failed_cables_1based"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let b = |i: usize, d: usize| attach.as_ref().map_or(0.0, |a| a[i][d]);
    if kind == "2t" || kind == "1r2t" {
        let cables = (0..anchors.len())
            .map(|i| CableDef {
                anchor: [anchors[i][0], anchors[i][1]],
                attach: [b(i, 0), b(i, 1)],
                cable,
            })
            .collect();
        let wrench = [w[0], w[1], if kind == "1r2t" { w[2] } else { 0.0 }];
        let kind = if kind == "2t" { Kind::T2 } else { Kind::R1T2 };
        let mut r = Robot::new(&RobotDef {
            kind,
            cables,
            mass,
            g,
            wrench,
        })
        .unwrap();
        for &f in &failed {
            r = r.with_failure(Failure::Cable(f - 1)).unwrap();
        }
        let phi = case["orient"].as_f64().unwrap_or(0.0) * DEG;
        Posed::Planar(Box::new(r.at_phi(phi)), [pose[0], pose[1]])
    } else {
        let cables = (0..anchors.len())
            .map(|i| SpatialCableDef {
                anchor: [anchors[i][0], anchors[i][1], anchors[i][2]],
                attach: [b(i, 0), b(i, 1), b(i, 2)],
                cable,
            })
            .collect();
        let mut wrench = [0.0; 6];
        wrench[..w.len()].copy_from_slice(&w);
        let kind = if kind == "3t" {
            SpatialKind::T3
        } else {
            SpatialKind::R3T3
        };
        let mut r = SpatialRobot::new(&SpatialRobotDef {
            kind,
            cables,
            mass,
            g,
            wrench,
        })
        .unwrap();
        for &f in &failed {
            r = r.with_failure(Failure::Cable(f - 1)).unwrap();
        }
        let rpy = case["orient"].as_array().map_or([0.0; 3], |_| {
            let v = f64s(&case["orient"]);
            [v[0] * DEG, v[1] * DEG, v[2] * DEG]
        });
        Posed::Spatial(
            Box::new(r.at_rpy(rpy[0], rpy[1], rpy[2])),
            [pose[0], pose[1], pose[2]],
        )
    }
}

/// `|got − want| ≤ 1e-7 · max(|want|, 1)`: the golden file's 1e-7 relative, absolute
/// near λ* = 0 (a nominal wrench on a facet of Z).
fn capacity_close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-7 * want.abs().max(1.0)
}

/// Every wrench-set case of the golden file: λ* (1e-7 relative), set feasibility, each
/// vertex's feasibility in the box's odometer order, the nominal wrench's feasibility.
#[test]
fn golden_wrench_sets() {
    let doc: Value = serde_json::from_str(GOLDEN).unwrap();
    let mut seen = 0;
    for case in doc["cases"].as_array().unwrap() {
        let Some(spec) = case.get("wrench_set") else {
            continue;
        };
        let name = case["name"].as_str().unwrap();
        let kind = case["kind"].as_str().unwrap();
        let set = set_of(kind, spec);
        let posed = golden_posed(case);
        assert_eq!(
            set.n_vertices() as u64,
            case["set_vertices"].as_u64().unwrap(),
            "{name}: vertices"
        );
        let nominal = case["nominal_feasible"].as_bool().unwrap();
        assert_eq!(posed.nominal_feasible(), nominal, "{name}: nominal");
        let got = posed.capacity(&set);
        match case["capacity"].as_f64() {
            None => assert_eq!(got, None, "{name}: capacity"),
            Some(want) => {
                let got = got.unwrap_or_else(|| panic!("{name}: no capacity"));
                assert!(
                    capacity_close(got, want),
                    "{name}: capacity {got} != {want}"
                );
            }
        }
        let feasible = case["set_feasible"].as_bool().unwrap();
        assert_eq!(posed.set_feasible(&set), feasible, "{name}: set feasible");
        if let Some(v) = case["vertices_feasible"].as_array() {
            for (k, want) in v.iter().enumerate() {
                let want = want.as_bool().unwrap();
                assert_eq!(posed.vertex_feasible(&set, k), want, "{name}: vertex {k}");
            }
        }
        seen += 1;
    }
    assert_eq!(seen, 10, "wrench-set cases");
}

/// λ* by bisection on λ: the largest λ at which every vertex of `λ · set` holds (each
/// by the tension distribution), to 1e-9 relative; `None` if λ = 0 fails.
fn bisect(posed: &Posed, set: &WrenchSet) -> Option<f64> {
    let m = set.components();
    let scaled = |l: f64| {
        let v: Vec<Vec<f64>> = (0..set.n_vertices())
            .map(|k| set.vertex(k)[..m].iter().map(|x| x * l).collect())
            .collect();
        WrenchSet::from_vertices(m, &v).unwrap()
    };
    let holds = |l: f64| posed.set_feasible(&scaled(l));
    if !holds(0.0) {
        return None;
    }
    let mut hi = 1.0;
    while holds(hi) {
        hi *= 2.0;
        assert!(hi < 1e9, "λ unbounded");
    }
    let mut lo = if hi > 1.0 { hi / 2.0 } else { 0.0 };
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// A box of the given half-widths centred on zero (components past `h.len()` fixed).
fn sym_box(m: usize, h: &[f64]) -> WrenchSet {
    let b: Vec<[f64; 2]> = (0..m)
        .map(|j| h.get(j).map_or([0.0, 0.0], |&h| [-h, h]))
        .collect();
    WrenchSet::from_box(&b).unwrap()
}

/// `n` random poses in `lo..hi` whose nominal wrench is feasible, each with λ* of `set`
/// (hyperplane shifting) against bisection: 1e-7 relative. Returns how many λ* ≥ 1.
fn check_random(
    name: &str,
    base: &Posed,
    set: &WrenchSet,
    lo: &[f64],
    hi: &[f64],
    n: usize,
) -> usize {
    let mut rng = StdRng::seed_from_u64(18);
    let (mut done, mut tries, mut inside) = (0, 0, 0);
    while done < n {
        tries += 1;
        assert!(tries < 100 * n, "{name}: too few feasible poses");
        let q: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(a, b)| rng.random_range(*a..*b))
            .collect();
        let posed = base.with_pose(&q);
        if !posed.nominal_feasible() {
            continue;
        }
        let got = posed
            .capacity(set)
            .unwrap_or_else(|| panic!("{name} at {q:?}: no λ*"));
        let want = bisect(&posed, set).unwrap_or_else(|| panic!("{name} at {q:?}: λ = 0 fails"));
        assert!(
            (got - want).abs() <= 1e-7 * want.abs().max(1e-3),
            "{name} at {q:?}: λ* {got} != bisection {want}"
        );
        // Set feasibility by the vertices agrees with λ* ≥ 1 (away from λ* = 1).
        if (got - 1.0).abs() > 1e-6 {
            assert_eq!(
                posed.set_feasible(set),
                got >= 1.0,
                "{name} at {q:?}: λ* = {got}"
            );
        }
        inside += (got >= 1.0) as usize;
        done += 1;
    }
    inside
}

fn planar(kind: Kind, anchors: &[[f64; 2]], attach: &[[f64; 2]], mass: f64) -> Robot {
    Robot::new(&RobotDef {
        kind,
        cables: anchors
            .iter()
            .zip(attach)
            .map(|(a, b)| CableDef {
                anchor: *a,
                attach: *b,
                cable: Cable::thesis(),
            })
            .collect(),
        mass,
        g: 9.81,
        wrench: [0.0; 3],
    })
    .unwrap()
}

fn spatial(
    kind: SpatialKind,
    anchors: &[[f64; 3]],
    attach: &[[f64; 3]],
    mass: f64,
    tau: [f64; 2],
) -> SpatialRobot {
    let cable = Cable::from_diameter(57.3e9, 0.0015, 0.3, tau[0], tau[1]);
    SpatialRobot::new(&SpatialRobotDef {
        kind,
        cables: anchors
            .iter()
            .zip(attach)
            .map(|(a, b)| SpatialCableDef {
                anchor: *a,
                attach: *b,
                cable,
            })
            .collect(),
        mass,
        g: 9.81,
        wrench: [0.0; 6],
    })
    .unwrap()
}

const RECT: [[f64; 2]; 4] = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];

/// IPAnema 1's frame and platform (MODEL-SPATIAL §7).
fn ipanema_parts() -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let a = [[-2.0, 1.5], [2.0, 1.5], [2.0, -1.5], [-2.0, -1.5]];
    let b = [[-0.06, 0.06], [0.06, 0.06], [0.06, -0.06], [-0.06, -0.06]];
    let mut anchors = Vec::new();
    let mut attach = Vec::new();
    for z in [2.0, 0.0] {
        for i in 0..4 {
            anchors.push([a[i][0], a[i][1], z]);
            attach.push([b[i][0], b[i][1], 0.0]);
        }
    }
    (anchors, attach)
}

/// λ* against bisection at 200 random poses of each planar kind (2T with r = 1 and
/// r = 2, 1R2T with r = 1), some in and some out of the set's map.
#[test]
fn capacity_equals_bisection_planar() {
    // Anchors on the unit circle at 45°, 135° and 285°.
    let tri = [45.0f64, 135.0, 285.0].map(|a| [(a * DEG).cos(), (a * DEG).sin()]);
    let t2r1 = planar(Kind::T2, &tri, &[[0.0; 2]; 3], 2.0).at_phi(0.0);
    let t2r2 = planar(Kind::T2, &RECT, &[[0.0; 2]; 4], 2.0).at_phi(0.0);
    let c = 0.125 / 2f64.sqrt();
    let att = [[-c, -c], [c, -c], [c, c], [-c, c]];
    let body = planar(Kind::R1T2, &RECT, &att, 2.0).at_phi(5.0 * DEG);
    let lists =
        WrenchSet::from_vertices(2, &[[150.0, 0.0], [-80.0, 120.0], [0.0, -300.0]]).unwrap();
    let cases = [
        (
            "2t r = 1",
            Posed::Planar(Box::new(t2r1), [0.0; 2]),
            sym_box(2, &[20.0, 30.0]),
        ),
        (
            "2t r = 2",
            Posed::Planar(Box::new(t2r2), [0.0; 2]),
            sym_box(2, &[100.0, 60.0]),
        ),
        (
            "2t r = 2 list",
            Posed::Planar(Box::new(t2r2), [0.0; 2]),
            lists,
        ),
        (
            "1r2t",
            Posed::Planar(Box::new(body), [0.0; 2]),
            sym_box(3, &[20.0, 20.0, 1.0]),
        ),
    ];
    for (name, base, set) in &cases {
        let inside = check_random(name, base, set, &[-0.9, -0.7], &[0.9, 0.7], 200);
        assert!(
            inside > 0 && inside < 200,
            "{name}: {inside} of 200 hold the set"
        );
    }
}

/// λ* against bisection at 200 random poses of each spatial kind: the 3T crane (r = 1,
/// and r = 0 after a cable failure), IPAnema 1 (r = 2) with a 4-D box, a 10-cable 3R3T
/// robot (r = 4: normals from up to four non-basis columns, cofactor determinants).
#[test]
fn capacity_equals_bisection_spatial() {
    let crane_a = [
        [-2.0, -1.5, 3.0],
        [2.0, -1.5, 3.0],
        [2.0, 1.5, 3.0],
        [-2.0, 1.5, 3.0],
    ];
    let crane = spatial(
        SpatialKind::T3,
        &crane_a,
        &[[0.0; 3]; 4],
        10.0,
        [5.0, 500.0],
    );
    let (ia, ib) = ipanema_parts();
    let ipa = spatial(SpatialKind::R3T3, &ia, &ib, 25.0, [0.0, 720.0]);
    let (mut xa, mut xb) = (ia.clone(), ib.clone());
    xa.extend([[0.0, 1.8, 2.2], [0.0, -1.8, -0.2]]);
    xb.extend([[0.0, 0.06, 0.02], [0.0, -0.06, -0.02]]);
    let ten = spatial(SpatialKind::R3T3, &xa, &xb, 25.0, [0.0, 720.0]);
    let rot = |r: &SpatialRobot| r.at_rpy(3.0 * DEG, -2.0 * DEG, 4.0 * DEG);
    let broken = crane.with_failure(Failure::Cable(0)).unwrap();
    let cases = [
        ("3t r = 1", rot(&crane), sym_box(3, &[10.0, 10.0, 40.0])),
        ("3t r = 0", rot(&broken), sym_box(3, &[5.0, 5.0, 20.0])),
        (
            "3r3t r = 2",
            rot(&ipa),
            sym_box(6, &[20.0, 20.0, 30.0, 0.0, 0.0, 1.0]),
        ),
        ("3r3t r = 4", rot(&ten), sym_box(6, &[20.0, 0.0, 0.0, 2.0])),
    ];
    for (name, o, set) in cases {
        let (lo, hi) = if name.starts_with("3t") {
            ([-1.8, -1.3, 0.2], [1.8, 1.3, 2.8])
        } else {
            ([-1.0, -0.8, 0.3], [1.0, 0.8, 1.7])
        };
        let base = Posed::Spatial(Box::new(o), [0.0; 3]);
        let inside = check_random(name, &base, &set, &lo, &hi, 200);
        assert!(inside > 0, "{name}: no pose holds the set");
    }
}

/// A box's vertices run in odometer order over the components with lo < hi (the first
/// slowest); a list keeps its order; bad input is refused with the field named.
#[test]
fn vertices_and_errors() {
    let b = WrenchSet::from_box(&[[-1.0, 1.0], [0.0, 0.0], [2.0, 3.0]]).unwrap();
    assert_eq!(b.n_vertices(), 4);
    let v: Vec<[f64; 3]> = (0..4)
        .map(|k| [b.vertex(k)[0], b.vertex(k)[1], b.vertex(k)[2]])
        .collect();
    assert_eq!(
        v,
        [
            [-1.0, 0.0, 2.0],
            [-1.0, 0.0, 3.0],
            [1.0, 0.0, 2.0],
            [1.0, 0.0, 3.0]
        ]
    );
    assert_eq!(WrenchSet::from_box(&[[0.0; 2]; 6]).unwrap().n_vertices(), 1);
    assert!(WrenchSet::from_box(&[[0.0; 2]; 6]).unwrap().is_zero());
    assert_eq!(
        WrenchSet::from_box(&[[1.0, -1.0], [0.0, 0.0]]),
        Err(ModelError::SetInterval {
            component: 1,
            lo: 1.0,
            hi: -1.0
        })
    );
    let empty: [[f64; 2]; 0] = [];
    assert!(matches!(
        WrenchSet::from_vertices(2, &empty),
        Err(ModelError::SetVertexCount { got: 0, .. })
    ));
    let err = WrenchSet::from_vertices(3, &[vec![1.0, 2.0, 3.0], vec![1.0, 2.0]]).unwrap_err();
    assert_eq!(
        err,
        ModelError::SetVertexLength {
            vertex: 2,
            got: 2,
            want: 3
        }
    );
    assert!(
        err.to_string().contains("vertex 2 has 2 components"),
        "{err}"
    );
    assert!(WrenchSet::from_box(&[[0.0, f64::NAN], [0.0, 0.0]]).is_err());
}

/// λ* scales inversely with the set (`λ*(s · W) = λ*(W) / s`) and a list of a box's
/// vertices gives the box's λ* (the O(M) box support against the vertex maximum).
#[test]
fn capacity_scales_and_box_equals_its_vertex_list() {
    let (ia, ib) = ipanema_parts();
    let o = spatial(SpatialKind::R3T3, &ia, &ib, 25.0, [0.0, 720.0]).at_rpy(0.0, 0.0, 0.1);
    let p = [0.1, -0.2, 1.1];
    let h = [20.0, 20.0, 30.0, 2.0, 2.0, 1.0];
    let bx = sym_box(6, &h);
    let list: Vec<Vec<f64>> = (0..64).map(|k| bx.vertex(k).to_vec()).collect();
    let lv = WrenchSet::from_vertices(6, &list).unwrap();
    let l1 = o.capacity(p, &bx).unwrap();
    let l2 = o.capacity(p, &lv).unwrap();
    assert!((l1 - l2).abs() <= 1e-12 * l1, "{l1} {l2}");
    let h3: Vec<f64> = h.iter().map(|x| 3.0 * x).collect();
    let l3 = o.capacity(p, &sym_box(6, &h3)).unwrap();
    assert!((3.0 * l3 - l1).abs() <= 1e-12 * l1, "{l1} {l3}");
}
