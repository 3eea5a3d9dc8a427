//! The jobs-table statistics of a map, for every robot kind: the running accumulator
//! ([`Acc`]), a job's values ([`JobStats`]) and the one table of them ([`STATS`]: name,
//! unit, getter, kinds) that the jobs tables, the optimiser and the plots read.
use super::grid::MapGrid;
use super::spec::Analysis;
use crate::model::Status;

/// Running min / max / sum of one index over map poses.
#[derive(Clone, Copy, Debug)]
pub struct Stat {
    pub min: f64,
    pub max: f64,
    pub sum: f64,
    pub n: u64,
}

impl Default for Stat {
    fn default() -> Self {
        Stat {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sum: 0.0,
            n: 0,
        }
    }
}

impl Stat {
    #[inline]
    pub(crate) fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
            self.sum += v;
            self.n += 1;
        }
    }
    pub(crate) fn merge(&mut self, o: &Stat) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        self.sum += o.sum;
        self.n += o.n;
    }
    pub(crate) fn min(&self) -> f64 {
        if self.n > 0 { self.min } else { f64::NAN }
    }
    pub(crate) fn max(&self) -> f64 {
        if self.n > 0 { self.max } else { f64::NAN }
    }
    pub(crate) fn mean(&self) -> f64 {
        if self.n > 0 {
            self.sum / self.n as f64
        } else {
            f64::NAN
        }
    }
}

/// What the statistics read of one map pose. `k`: directional stiffness along X, Y, Z
/// and about X, Y, Z (NaN where the kind has none).
#[derive(Clone, Copy, Debug)]
pub struct PoseStat {
    pub k: [f64; 6],
    pub kappa: f64,
    /// Planar robots' stiffness-ellipse area (NaN for spatial robots).
    pub ellipse_area: f64,
    /// Spatial robots' stiffness-ellipsoid volume (NaN for planar robots).
    pub ellipsoid_volume: f64,
    /// The lowest natural frequency, Hz (NaN when frequencies are off).
    pub f1: f64,
}

/// Partial statistics of some poses of one job; merged in chunk order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Acc {
    pub feasible: u64,
    pub map: u64,
    pub req: u64,
    /// Directional stiffness along X, Y, Z and about X, Y, Z.
    pub k: [Stat; 6],
    pub kappa: Stat,
    pub ellipse: Stat,
    pub ellipsoid: Stat,
    /// Poses of status `interference`.
    pub interference: u64,
    /// `min_cable_distance` over the map poses.
    pub cable_distance: Stat,
    pub f1: Stat,
}

impl Acc {
    pub fn merge(&mut self, o: &Acc) {
        self.feasible += o.feasible;
        self.map += o.map;
        self.req += o.req;
        for (a, b) in self.k.iter_mut().zip(&o.k) {
            a.merge(b);
        }
        self.kappa.merge(&o.kappa);
        self.ellipse.merge(&o.ellipse);
        self.ellipsoid.merge(&o.ellipsoid);
        self.interference += o.interference;
        self.cable_distance.merge(&o.cable_distance);
        self.f1.merge(&o.f1);
    }

    /// Counts a pose of status `st` whose least cable distance is `d` (after
    /// [`Acc::add_pose`], when interference is checked).
    #[inline]
    pub(crate) fn add_interference(&mut self, st: Status, d: Option<f64>) {
        match (st, d) {
            (Status::Interference, _) => self.interference += 1,
            (Status::Feasible, Some(d)) => self.cable_distance.add(d),
            _ => {}
        }
    }

    /// Adds one pose of status `st`; `read` is called only for a map pose. `dirs` says
    /// which directions of [`PoseStat::k`] the robot kind has.
    #[inline]
    pub(crate) fn add_pose(
        &mut self,
        analysis: &Analysis,
        dirs: &[bool; 6],
        st: Status,
        read: impl FnOnce() -> PoseStat,
    ) {
        if st.has_tensions() {
            self.feasible += 1;
        }
        if st != Status::Feasible {
            return;
        }
        self.map += 1;
        let p = read();
        for ((s, &v), &has) in self.k.iter_mut().zip(&p.k).zip(dirs) {
            if has {
                s.add(v);
            }
        }
        self.kappa.add(p.kappa);
        self.ellipse.add(p.ellipse_area);
        self.ellipsoid.add(p.ellipsoid_volume);
        self.f1.add(p.f1);
        let a = analysis;
        let mins = [
            a.min_kx, a.min_ky, a.min_kz, a.min_krx, a.min_kry, a.min_krz,
        ];
        if mins
            .iter()
            .zip(&p.k)
            .all(|(m, k)| m.is_none_or(|m| *k >= m))
            && a.min_f1.is_none_or(|m| p.f1 >= m)
        {
            self.req += 1;
        }
    }

    /// The jobs-table statistics of a whole grid (a planar grid is one slice).
    pub fn finish(&self, grid: &MapGrid) -> JobStats {
        let cell_area = grid.xy.cell_area();
        let slice = grid.is_slice();
        let area = |n: u64| {
            if slice {
                n as f64 * cell_area
            } else {
                f64::NAN
            }
        };
        let cell_volume = grid.cell_volume();
        let [kx, ky, kz, krx, kry, krz] = self.k;
        JobStats {
            grid_points: grid.points(),
            grid_z_points: grid.z.n,
            cell_area,
            feasible_count: self.feasible,
            map_count: self.map,
            req_count: self.req,
            area: area(self.map),
            area_req: area(self.req),
            cell_volume,
            volume: self.map as f64 * cell_volume,
            volume_req: self.req as f64 * cell_volume,
            max_kx: kx.max(),
            mean_kx: kx.mean(),
            min_kx: kx.min(),
            max_ky: ky.max(),
            mean_ky: ky.mean(),
            min_ky: ky.min(),
            max_kz: kz.max(),
            mean_kz: kz.mean(),
            min_kz: kz.min(),
            max_krx: krx.max(),
            mean_krx: krx.mean(),
            min_krx: krx.min(),
            max_kry: kry.max(),
            mean_kry: kry.mean(),
            min_kry: kry.min(),
            max_krz: krz.max(),
            mean_krz: krz.mean(),
            min_krz: krz.min(),
            max_kappa: self.kappa.max(),
            mean_kappa: self.kappa.mean(),
            min_kappa: self.kappa.min(),
            max_ellipse_area: self.ellipse.max(),
            mean_ellipse_area: self.ellipse.mean(),
            max_ellipsoid_volume: self.ellipsoid.max(),
            mean_ellipsoid_volume: self.ellipsoid.mean(),
            interference_count: self.interference,
            min_cable_distance: self.cable_distance.min(),
            min_f1: self.f1.min(),
            mean_f1: self.f1.mean(),
        }
    }
}

/// Every statistic of a jobs-table row (NaN where the column is null). The fields and
/// their columns are listed in [`STATS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobStats {
    pub grid_points: u64,
    pub grid_z_points: u32,
    pub cell_area: f64,
    /// Poses with feasible tensions (positive definite or not).
    pub feasible_count: u64,
    /// Poses in the map: feasible and K positive definite.
    pub map_count: u64,
    /// Map poses that also meet the minimum stiffness (and frequency).
    pub req_count: u64,
    /// Map area (NaN for a spatial grid of several z values).
    pub area: f64,
    pub area_req: f64,
    /// `ΔxΔyΔz` and the map volume (NaN for a slice, and so for planar grids).
    pub cell_volume: f64,
    pub volume: f64,
    pub volume_req: f64,
    pub max_kx: f64,
    pub mean_kx: f64,
    pub min_kx: f64,
    pub max_ky: f64,
    pub mean_ky: f64,
    pub min_ky: f64,
    pub max_kz: f64,
    pub mean_kz: f64,
    pub min_kz: f64,
    pub max_krx: f64,
    pub mean_krx: f64,
    pub min_krx: f64,
    pub max_kry: f64,
    pub mean_kry: f64,
    pub min_kry: f64,
    pub max_krz: f64,
    pub mean_krz: f64,
    pub min_krz: f64,
    pub max_kappa: f64,
    pub mean_kappa: f64,
    pub min_kappa: f64,
    pub max_ellipse_area: f64,
    pub mean_ellipse_area: f64,
    pub max_ellipsoid_volume: f64,
    pub mean_ellipsoid_volume: f64,
    /// Poses that pass everything else but interfere (MODEL-WORKSPACE §2).
    pub interference_count: u64,
    /// Least `min_cable_distance` over the map (NaN when none is checked).
    pub min_cable_distance: f64,
    /// Min and mean over the map of the lowest natural frequency f_1 (Hz).
    pub min_f1: f64,
    pub mean_f1: f64,
}

/// One statistic's value, typed like its column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StatValue {
    U64(u64),
    U32(u32),
    /// NaN where the column is null.
    F64(f64),
}

impl StatValue {
    pub fn as_u64(self) -> u64 {
        match self {
            StatValue::U64(v) => v,
            StatValue::U32(v) => v as u64,
            StatValue::F64(v) => v as u64,
        }
    }
    pub fn as_u32(self) -> u32 {
        self.as_u64() as u32
    }
    pub fn as_f64(self) -> f64 {
        match self {
            StatValue::U64(v) => v as f64,
            StatValue::U32(v) => v as f64,
            StatValue::F64(v) => v,
        }
    }
}

/// One jobs-table statistic: its column name, unit (schema spelling), the robot kinds
/// whose jobs have it and how to read it from [`JobStats`].
pub struct StatDef {
    pub name: &'static str,
    pub unit: &'static str,
    /// Robot kinds (`2t`, `1r2t`, `3t`, `3r3t`) whose jobs have it.
    pub kinds: &'static [&'static str],
    pub get: fn(&JobStats) -> StatValue,
}

impl StatDef {
    /// Whether jobs of robot kind `kind` (e.g. `3t`) have this statistic.
    pub fn has_kind(&self, kind: &str) -> bool {
        self.kinds.contains(&kind)
    }
}

const ALL: &[&str] = &["2t", "1r2t", "3t", "3r3t"];
const PLANAR: &[&str] = &["2t", "1r2t"];
const SPATIAL: &[&str] = &["3t", "3r3t"];
const ROT_Z: &[&str] = &["1r2t", "3r3t"];
const RIGID3: &[&str] = &["3r3t"];

macro_rules! stat {
    ($name:ident, $unit:literal, $kinds:expr, $ty:ident) => {
        StatDef {
            name: stringify!($name),
            unit: $unit,
            kinds: $kinds,
            get: |s| StatValue::$ty(s.$name),
        }
    };
}

/// Every jobs-table statistic, in jobs.v3 column order (jobs.v2 has those before
/// `interference_count`, jobs.v1 those of planar kinds among them; planar v3 jobs those of
/// planar kinds).
pub const STATS: &[StatDef] = &[
    stat!(grid_points, "", ALL, U64),
    stat!(cell_area, "m^2", ALL, F64),
    stat!(feasible_count, "", ALL, U64),
    stat!(map_count, "", ALL, U64),
    stat!(req_count, "", ALL, U64),
    stat!(area, "m^2", ALL, F64),
    stat!(area_req, "m^2", ALL, F64),
    stat!(max_kx, "N/m", ALL, F64),
    stat!(mean_kx, "N/m", ALL, F64),
    stat!(min_kx, "N/m", ALL, F64),
    stat!(max_ky, "N/m", ALL, F64),
    stat!(mean_ky, "N/m", ALL, F64),
    stat!(min_ky, "N/m", ALL, F64),
    stat!(max_krz, "N*m/rad", ROT_Z, F64),
    stat!(mean_krz, "N*m/rad", ROT_Z, F64),
    stat!(min_krz, "N*m/rad", ROT_Z, F64),
    stat!(max_kappa, "1", ALL, F64),
    stat!(mean_kappa, "1", ALL, F64),
    stat!(min_kappa, "1", ALL, F64),
    stat!(max_ellipse_area, "N^2/m^2", PLANAR, F64),
    stat!(mean_ellipse_area, "N^2/m^2", PLANAR, F64),
    stat!(grid_z_points, "", SPATIAL, U32),
    stat!(cell_volume, "m^3", SPATIAL, F64),
    stat!(volume, "m^3", SPATIAL, F64),
    stat!(volume_req, "m^3", SPATIAL, F64),
    stat!(max_kz, "N/m", SPATIAL, F64),
    stat!(mean_kz, "N/m", SPATIAL, F64),
    stat!(min_kz, "N/m", SPATIAL, F64),
    stat!(max_krx, "N*m/rad", RIGID3, F64),
    stat!(mean_krx, "N*m/rad", RIGID3, F64),
    stat!(min_krx, "N*m/rad", RIGID3, F64),
    stat!(max_kry, "N*m/rad", RIGID3, F64),
    stat!(mean_kry, "N*m/rad", RIGID3, F64),
    stat!(min_kry, "N*m/rad", RIGID3, F64),
    stat!(max_ellipsoid_volume, "N^3/m^3", SPATIAL, F64),
    stat!(mean_ellipsoid_volume, "N^3/m^3", SPATIAL, F64),
    stat!(interference_count, "", ALL, U64),
    stat!(min_cable_distance, "m", ALL, F64),
    stat!(min_f1, "Hz", ALL, F64),
    stat!(mean_f1, "Hz", ALL, F64),
];

/// The statistic of column `name` (None for a column that is not a map statistic).
pub fn stat(name: &str) -> Option<&'static StatDef> {
    STATS.iter().find(|d| d.name == name)
}

impl JobStats {
    /// The value of jobs column `name` as f64 (None for a column that is not a map
    /// statistic).
    pub fn get(&self, name: &str) -> Option<f64> {
        stat(name).map(|d| (d.get)(self).as_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lake::TableSchema;

    #[test]
    fn stat_empty_is_nan() {
        let s = Stat::default();
        assert!(s.mean().is_nan() && s.max().is_nan() && s.min().is_nan());
        let mut a = Stat::default();
        a.add(2.0);
        a.add(f64::NAN);
        a.add(4.0);
        assert_eq!((a.min(), a.max(), a.mean()), (2.0, 4.0, 3.0));
    }

    /// The table lists the statistic columns of jobs.v3 in order, with the schema's units
    /// and types; planar jobs.v3 has exactly those of planar kinds, jobs.v1 those of planar
    /// kinds among jobs.v2's, in the same order.
    #[test]
    fn table_follows_the_jobs_schemas() {
        let v2 = TableSchema::jobs_v3();
        let stats: Vec<_> = v2
            .columns
            .iter()
            .filter(|c| stat(&c.name).is_some())
            .collect();
        let names: Vec<&str> = stats.iter().map(|c| c.name.as_str()).collect();
        let want: Vec<&str> = STATS.iter().map(|d| d.name).collect();
        assert_eq!(names, want);
        let grid = super::super::spec::Grid {
            x0: 0.0,
            dx: 1.0,
            nx: 2,
            y0: 0.0,
            dy: 1.0,
            ny: 2,
        };
        let sample = Acc::default().finish(&MapGrid::planar(grid));
        for (c, d) in stats.iter().zip(STATS) {
            assert_eq!(c.unit, d.unit, "{}", d.name);
            let ty = match (d.get)(&sample) {
                StatValue::U64(_) => "uint64",
                StatValue::U32(_) => "uint32",
                StatValue::F64(_) => "float64",
            };
            assert_eq!(c.ty, ty, "{}", d.name);
        }
        let v1: Vec<&str> = TableSchema::jobs_v3_for(false)
            .columns
            .iter()
            .filter(|c| stat(&c.name).is_some())
            .map(|c| c.name.as_str())
            .collect();
        let planar: Vec<&str> = STATS
            .iter()
            .filter(|d| d.has_kind("2t") || d.has_kind("1r2t"))
            .map(|d| d.name)
            .collect();
        assert_eq!(v1, planar);
        // jobs.v1: the planar ones among jobs.v2's.
        let v1: Vec<&str> = TableSchema::jobs()
            .columns
            .iter()
            .filter(|c| stat(&c.name).is_some())
            .map(|c| c.name.as_str())
            .collect();
        let in_v2 = |n: &str| TableSchema::jobs_v2().index_of(n).is_some();
        let planar: Vec<&str> = planar.into_iter().filter(|n| in_v2(n)).collect();
        assert_eq!(v1, planar);
    }
}
