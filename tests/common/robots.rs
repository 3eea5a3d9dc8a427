//! The thesis robots (MODEL.md §8), defined once: plain numbers, and the TOML a spec
//! writes for them. Used by the integration tests (`tests/common`) and, through
//! `#[path]`, by the unit tests of every crate (`cdpr-model`, `cdpr-core`, `cdpr`), so it depends on nothing.
#![allow(dead_code, unused_macros)]

/// The thesis cable: 7×7 stainless rope, E = 57.3 GPa, d = 1.5 mm, l_c = 0.3 m.
pub const E: f64 = 57.3e9;
pub const DIAMETER: f64 = 0.0015;
pub const LC: f64 = 0.3;
/// Tension bounds in newtons.
pub const TAU_MIN: f64 = 5.0;
pub const TAU_MAX: f64 = 500.0;
/// Platform mass when gravity is on, kg.
pub const MASS: f64 = 2.0;

/// Rectangle anchors; cable i goes to anchor i.
pub const RECT: [[f64; 2]; 4] = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
/// Platform radius of the rectangle robots' attachments.
pub const RADIUS: f64 = 0.125;
/// Attachment angles (degrees) of the rectangle robots: (a) "two cable attachments",
/// (b) "symmetrical", (c) "crossed".
pub const RECT_A: [f64; 4] = [180.0, 0.0, 0.0, 180.0];
pub const RECT_B: [f64; 4] = [225.0, 315.0, 45.0, 135.0];
pub const RECT_C: [f64; 4] = [135.0, 45.0, 315.0, 225.0];
/// Anchor angles (degrees) of the 2T 3-cable robot on the unit circle.
pub const CIRCLE3: [f64; 3] = [45.0, 165.0, 285.0];

/// Point `radius·(cos, sin)` of angle `deg`.
pub fn polar(radius: f64, deg: f64) -> [f64; 2] {
    let r = deg.to_radians();
    [radius * r.cos(), radius * r.sin()]
}

/// Attachment points of a rectangle robot with angles `deg`.
pub fn attachments(deg: &[f64]) -> Vec<[f64; 2]> {
    deg.iter().map(|d| polar(RADIUS, *d)).collect()
}

/// Points of the unit circle at angles `deg`.
pub fn on_unit_circle(deg: &[f64]) -> Vec<[f64; 2]> {
    deg.iter().map(|d| polar(1.0, *d)).collect()
}

/// The `[cable]` table of the thesis cable ([`E`], [`DIAMETER`], [`LC`], [`TAU_MIN`],
/// [`TAU_MAX`]) as a literal, so that const specs can `concat!` it.
macro_rules! thesis_cable_toml {
    () => {
        "[cable]\nE = 57.3e9\ndiameter = 0.0015\nlc = 0.3\ntau_min = 5.0\ntau_max = 500.0\n"
    };
}

/// `[robot]`, `[cable]` and `[[cables]]` of the suspended 3T crane (10 kg, thesis cable)
/// under the four top corners (±2, ±1.5, 3) of a 4 × 3 × 3 m frame
/// (`sweeps/spatial/crane3t_4cables.toml`'s robot), as a literal for `concat!`.
macro_rules! crane3t_toml {
    () => {
        concat!(
            "[robot]\nkind = \"3t\"\nmass = 10.0\n",
            thesis_cable_toml!(),
            "[[cables]]\nanchor = [-2.0, -1.5, 3.0]\n[[cables]]\nanchor = [2.0, -1.5, 3.0]\n",
            "[[cables]]\nanchor = [2.0, 1.5, 3.0]\n[[cables]]\nanchor = [-2.0, 1.5, 3.0]\n",
        )
    };
}

/// The `[cable]` table of the thesis cable.
pub fn cable_toml() -> String {
    thesis_cable_toml!().to_string()
}

/// `[[cables]]` entries of the rectangle anchors `which` (0-based), each with the
/// attachment of angle `attach_deg[i]` when given (1R2T) and `anchor = [...]`.
pub fn rect_cables_toml(which: &[usize], attach_deg: Option<&[f64; 4]>) -> String {
    let mut s = String::new();
    for &i in which {
        let a = RECT[i];
        s.push_str(&format!("[[cables]]\nanchor = [{:.1}, {}]\n", a[0], a[1]));
        if let Some(deg) = attach_deg {
            s.push_str(&format!(
                "attach = {{ radius = {RADIUS}, angle_deg = {} }}\n",
                deg[i]
            ));
        }
    }
    s
}

/// IPAnema 1 (MODEL-SPATIAL §7; `golden/spatial_poses.json` `robots`): frame anchors,
/// upper four then lower four; cables i and i + 4 share an attachment point.
pub const IPANEMA_ANCHORS: [[f64; 3]; 8] = [
    [-2.0, 1.5, 2.0],
    [2.0, 1.5, 2.0],
    [2.0, -1.5, 2.0],
    [-2.0, -1.5, 2.0],
    [-2.0, 1.5, 0.0],
    [2.0, 1.5, 0.0],
    [2.0, -1.5, 0.0],
    [-2.0, -1.5, 0.0],
];
/// IPAnema 1 platform attachments (m, platform frame).
pub const IPANEMA_ATTACH: [[f64; 3]; 8] = [
    [-0.06, 0.06, 0.0],
    [0.06, 0.06, 0.0],
    [0.06, -0.06, 0.0],
    [-0.06, -0.06, 0.0],
    [-0.06, 0.06, 0.0],
    [0.06, 0.06, 0.0],
    [0.06, -0.06, 0.0],
    [-0.06, -0.06, 0.0],
];

/// The spec head of IPAnema 1 named `name`: `[robot]` (3r3t, 25 kg), `[cable]` (the
/// WireX rope, 720 N winches) and its eight `[[cables]]`. `rail1`, if given, replaces
/// cable 1's fixed anchor (e.g. `rail = { segment = … }\nat = [0.5, 1.0]`).
pub fn ipanema_toml(name: &str, rail1: Option<&str>) -> String {
    let mut s = format!(
        "name = \"{name}\"\n[robot]\nkind = \"3r3t\"\nmass = 25.0\n[cable]\narea = 3.14e-4\n\
         E = 1.1e11\nlc = 0.0\ntau_min = 0.0\ntau_max = 720.0\n"
    );
    for (i, (a, b)) in IPANEMA_ANCHORS.iter().zip(IPANEMA_ATTACH).enumerate() {
        match (i, rail1) {
            (0, Some(r)) => s += &format!("[[cables]]\n{r}\n"),
            _ => {
                s += &format!(
                    "[[cables]]\nanchor = [{:?}, {:?}, {:?}]\n",
                    a[0], a[1], a[2]
                )
            }
        }
        s += &format!("attach = [{:?}, {:?}, {:?}]\n", b[0], b[1], b[2]);
    }
    s
}

/// `[robot]` and `[cable]` of the thesis's planar point-mass robot in the horizontal
/// plane (g = 0; the thesis cable above), for test specs.
pub const ROBOT_2T_FLAT_TOML: &str = r#"[robot]
kind = "2t"
mass = 2.0
g = 0.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
"#;
