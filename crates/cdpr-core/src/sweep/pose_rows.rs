//! Per-pose output rows of one chunk in column form, for planar (poses.v1) and spatial
//! (poses.v2) jobs; value columns are reached by their schema name ([`VALUE_COLUMNS`]).
use super::grid::MapGrid;
use crate::model::Status;

/// The value columns of pose rows by poses-schema name, in storage order: poses.v1's
/// (planar rows hold these), then poses.v2's (spatial rows hold all).
pub const VALUE_COLUMNS: [&str; 90] = [
    "kx",
    "ky",
    "krz",
    "ke_x",
    "ke_y",
    "kappa",
    "ellipse_area",
    "energy_x",
    "energy_y",
    "energy_rz",
    "k_xx",
    "k_xy",
    "k_xrz",
    "k_yy",
    "k_yrz",
    "k_rzrz",
    "c_xx",
    "c_xy",
    "c_xrz",
    "c_yy",
    "c_yrz",
    "c_rzrz",
    "kz",
    "krx",
    "kry",
    "ke_z",
    "ellipsoid_volume",
    "energy_z",
    "energy_rx",
    "energy_ry",
    "k_xz",
    "k_xrx",
    "k_xry",
    "k_yx",
    "k_yz",
    "k_yrx",
    "k_yry",
    "k_zx",
    "k_zy",
    "k_zz",
    "k_zrx",
    "k_zry",
    "k_zrz",
    "k_rxx",
    "k_rxy",
    "k_rxz",
    "k_rxrx",
    "k_rxry",
    "k_rxrz",
    "k_ryx",
    "k_ryy",
    "k_ryz",
    "k_ryrx",
    "k_ryry",
    "k_ryrz",
    "k_rzx",
    "k_rzy",
    "k_rzz",
    "k_rzrx",
    "k_rzry",
    "c_xz",
    "c_xrx",
    "c_xry",
    "c_yx",
    "c_yz",
    "c_yrx",
    "c_yry",
    "c_zx",
    "c_zy",
    "c_zz",
    "c_zrx",
    "c_zry",
    "c_zrz",
    "c_rxx",
    "c_rxy",
    "c_rxz",
    "c_rxrx",
    "c_rxry",
    "c_rxrz",
    "c_ryx",
    "c_ryy",
    "c_ryz",
    "c_ryrx",
    "c_ryry",
    "c_ryrz",
    "c_rzx",
    "c_rzy",
    "c_rzz",
    "c_rzrx",
    "c_rzry",
];

/// Offset of value column `name` in [`VALUE_COLUMNS`]; panics (at compile time in a
/// const) for a name that is not there.
pub const fn value_offset(name: &str) -> usize {
    let mut i = 0;
    while i < VALUE_COLUMNS.len() {
        if const_eq(VALUE_COLUMNS[i], name) {
            return i;
        }
        i += 1;
    }
    panic!("not a pose value column")
}

const fn const_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The offset of a value column, by name, evaluated at compile time.
macro_rules! at {
    ($name:literal) => {
        const { $crate::sweep::pose_rows::value_offset($name) }
    };
}
pub(crate) use at;

/// Value columns of planar rows (poses.v1): those before `kz`.
pub const PLANAR_VALUES: usize = value_offset("kz");
/// Value columns of spatial rows (poses.v2).
pub const SPATIAL_VALUES: usize = VALUE_COLUMNS.len();

/// Axis names of the rows and columns of K and C: `[δp, δθ]`.
pub const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
/// The K (and C) entries poses.v1 has (from `k_xx`, `c_xx`), in its order, as spatial
/// `(row, column)`: xx, xy, xrz, yy, yrz, rzrz.
pub const KC_V1: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 5), (1, 1), (1, 5), (5, 5)];

const fn kc_rest() -> [(usize, usize); 30] {
    let mut out = [(0, 0); 30];
    let (mut r, mut k) = (0, 0);
    while r < 6 {
        let mut c = 0;
        while c < 6 {
            let mut in_v1 = false;
            let mut j = 0;
            while j < 6 {
                if KC_V1[j].0 == r && KC_V1[j].1 == c {
                    in_v1 = true;
                }
                j += 1;
            }
            if !in_v1 {
                out[k] = (r, c);
                k += 1;
            }
            c += 1;
        }
        r += 1;
    }
    out
}

/// The other 30 entries of K (and C), row-major, that poses.v2 appends (from `k_xz`,
/// `c_xz`).
pub const KC_REST: [(usize, usize); 30] = kc_rest();

/// Per-pose output rows in column form; NaN means null.
#[derive(Clone, Debug, Default)]
pub struct PoseRows {
    /// Job id stamped on rows pushed from now on.
    pub job: u64,
    pub n_cables: usize,
    /// Spatial rows (poses.v2: `iz`, `z` and every value column); planar rows leave
    /// `iz` and `z` empty.
    pub spatial: bool,
    pub job_id: Vec<u64>,
    pub ix: Vec<u32>,
    pub iy: Vec<u32>,
    pub iz: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub status: Vec<Status>,
    /// The value columns, in [`VALUE_COLUMNS`] order. Only the push methods write them
    /// (they keep `n_valid` in step).
    pub(crate) vals: Vec<Vec<f64>>,
    /// Non-NaN values of each column of `vals`: lets [`poses_batch`] reuse one validity
    /// bitmap (`tau_valid`) for every column whose count equals the feasible rows', and
    /// an all-null one for columns without a value, instead of scanning each column.
    ///
    /// [`poses_batch`]: super::tables::poses_batch
    pub(crate) n_valid: Vec<usize>,
    /// `n_cables` tensions per row.
    pub tau: Vec<f64>,
    /// Whether the row's tau list is present (tensions feasible).
    pub tau_valid: Vec<bool>,
    /// One interference result per row when `[interference]` is given (the
    /// `min_cable_distance` and `interference` columns; null without).
    pub interference: Option<Vec<crate::model::Interference>>,
    /// poses.v3 rows (frequencies on): `f1` per row, and the `frequencies` lists as
    /// values with each row's count (0: null).
    pub dynamics: bool,
    pub f1: Vec<f64>,
    pub freq: Vec<f64>,
    pub freq_n: Vec<u8>,
}

impl PoseRows {
    /// Empty rows (planar or spatial) for a robot with `n_cables` cables, with room for
    /// `cap` poses.
    pub fn with_capacity(spatial: bool, n_cables: usize, cap: usize) -> PoseRows {
        let n_values = if spatial {
            SPATIAL_VALUES
        } else {
            PLANAR_VALUES
        };
        let zcap = if spatial { cap } else { 0 };
        PoseRows {
            job: 0,
            n_cables,
            spatial,
            job_id: Vec::with_capacity(cap),
            ix: Vec::with_capacity(cap),
            iy: Vec::with_capacity(cap),
            iz: Vec::with_capacity(zcap),
            x: Vec::with_capacity(cap),
            y: Vec::with_capacity(cap),
            z: Vec::with_capacity(zcap),
            status: Vec::with_capacity(cap),
            vals: (0..n_values).map(|_| Vec::with_capacity(cap)).collect(),
            n_valid: vec![0; n_values],
            tau: Vec::with_capacity(cap * n_cables),
            tau_valid: Vec::with_capacity(cap),
            interference: None,
            dynamics: false,
            f1: Vec::new(),
            freq: Vec::new(),
            freq_n: Vec::new(),
        }
    }
    /// The same rows as poses.v3 rows (with frequencies), room for `cap` poses.
    pub fn with_frequencies(mut self, cap: usize) -> PoseRows {
        self.dynamics = true;
        self.f1 = Vec::with_capacity(cap);
        self.freq = Vec::with_capacity(cap * 6);
        self.freq_n = Vec::with_capacity(cap);
        self
    }
    /// Pushes the frequencies of the row pushed last.
    #[inline]
    pub(crate) fn push_frequencies(&mut self, f: &crate::model::Frequencies) {
        self.f1.push(f.f1());
        self.freq.extend_from_slice(f.as_slice());
        self.freq_n.push(f.n as u8);
    }
    pub fn len(&self) -> usize {
        self.job_id.len()
    }
    pub fn is_empty(&self) -> bool {
        self.job_id.is_empty()
    }
    /// Pushes the grid index and position of one row (`iz`, `z` only for spatial rows).
    #[inline]
    pub(crate) fn push_position(&mut self, [ix, iy, iz]: [u32; 3], [x, y, z]: [f64; 3]) {
        self.job_id.push(self.job);
        self.ix.push(ix);
        self.iy.push(iy);
        self.x.push(x);
        self.y.push(y);
        if self.spatial {
            self.iz.push(iz);
            self.z.push(z);
        }
    }
    /// Pushes one row: its status, values (one per column of `vals`, NaN = null) and, if
    /// the tensions are feasible, the first `n_cables` of `tau`.
    #[inline]
    pub(crate) fn push(
        &mut self,
        (idx, p): ([u32; 3], [f64; 3]),
        status: Status,
        values: &[f64],
        tau: &[f64],
    ) {
        self.push_position(idx, p);
        self.status.push(status);
        let vals = self.vals.iter_mut().zip(&mut self.n_valid);
        for ((col, n), &x) in vals.zip(values) {
            col.push(x);
            *n += !x.is_nan() as usize;
        }
        let ok = status.has_tensions();
        for &t in &tau[..self.n_cables] {
            self.tau.push(if ok { t } else { f64::NAN });
        }
        self.tau_valid.push(ok);
    }
    /// Rows (status singular, no values) for every pose of grid rows `rows` of a job
    /// whose robot could not be built.
    pub fn push_degenerate(&mut self, grid: &MapGrid, rows: std::ops::Range<u64>) {
        let nan = [f64::NAN; SPATIAL_VALUES];
        let tau = [f64::NAN; crate::model::MAX_CABLES];
        let (xs, ys, zs) = (grid.xy.xs(), grid.xy.ys(), grid.zs());
        for row in rows {
            let (iz, iy) = grid.row(row);
            for ix in 0..grid.xy.nx {
                let p = [xs.at(ix), ys.at(iy), zs.at(iz)];
                self.push(([ix, iy, iz], p), Status::Singular, &nan, &tau);
                if let Some(v) = self.interference.as_mut() {
                    v.push(crate::model::Interference::default());
                }
                if self.dynamics {
                    self.push_frequencies(&crate::model::Frequencies::default());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lake::TableSchema;

    /// The value columns are the poses schemas' columns, in order, without the grid index,
    /// position, status and tau columns; the K and C names follow the entry tables.
    #[test]
    fn value_columns_follow_the_schemas() {
        let other = [
            "job_id",
            "ix",
            "iy",
            "iz",
            "x",
            "y",
            "z",
            "status",
            "tau",
            "min_cable_distance",
            "interference",
            "f1",
            "frequencies",
        ];
        for (table, n) in [
            (TableSchema::poses(), PLANAR_VALUES),
            (TableSchema::poses_v2(), SPATIAL_VALUES),
            (TableSchema::poses_v3_for(false), PLANAR_VALUES),
            (TableSchema::poses_v3_for(true), SPATIAL_VALUES),
        ] {
            let names: Vec<&str> = table
                .columns
                .iter()
                .map(|c| c.name.as_str())
                .filter(|c| !other.contains(c))
                .collect();
            assert_eq!(names, VALUE_COLUMNS[..n], "{}", table.id());
        }
        let name = |m: &str, (a, b): (usize, usize)| format!("{m}_{}{}", AXES[a], AXES[b]);
        for (j, &e) in KC_V1.iter().enumerate() {
            assert_eq!(VALUE_COLUMNS[at!("k_xx") + j], name("k", e));
            assert_eq!(VALUE_COLUMNS[at!("c_xx") + j], name("c", e));
        }
        for (j, &e) in KC_REST.iter().enumerate() {
            assert_eq!(VALUE_COLUMNS[at!("k_xz") + j], name("k", e));
            assert_eq!(VALUE_COLUMNS[at!("c_xz") + j], name("c", e));
        }
        assert_eq!(PLANAR_VALUES, 22);
    }
}
