//! The z values of a spatial job's grid, and which of them a map or a panel of slices
//! draws: the value nearest a requested z, the middle one, or K evenly chosen.
use crate::query::format::human_f64 as h;

/// Grid z values in grid order (`z[i]` is the value at grid index `iz[i]`).
#[derive(Debug, Clone, PartialEq)]
pub struct ZGrid {
    /// Grid indices along z, increasing.
    pub iz: Vec<i64>,
    /// The z value of each, m.
    pub z: Vec<f64>,
}

impl ZGrid {
    /// The grid `start + i*step`, i < n (a spec's `[grid] z`), as the lake stores it.
    pub fn from_axis(start: f64, step: f64, n: u32) -> ZGrid {
        let zs = crate::spec::DecimalSteps::new(start, step);
        ZGrid {
            iz: (0..n as i64).collect(),
            z: (0..n).map(|i| zs.at(i)).collect(),
        }
    }

    /// Number of z values.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// No z value at all.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }

    fn bounds(&self) -> (f64, f64) {
        let lo = self.z.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// `0.2 to 1.8 m (9 values, step 0.2 m)`.
    pub fn describe(&self) -> String {
        let (lo, hi) = self.bounds();
        if self.len() < 2 {
            return format!("the single value {} m", h(lo));
        }
        format!(
            "{} to {} m ({} values, step {} m)",
            h(lo),
            h(hi),
            self.len(),
            h((hi - lo) / (self.len() - 1) as f64)
        )
    }

    /// `0.2 to 1.8 m` (or `1 m` for one value).
    pub fn span(&self) -> String {
        let (lo, hi) = self.bounds();
        if self.len() < 2 {
            return format!("{} m", h(lo));
        }
        format!("{} to {} m", h(lo), h(hi))
    }

    /// The position of the value nearest `want` (ties: the lower one), or why `want` is
    /// not in the grid's z range (a tolerance of 1e-9 of the range, or 1e-9 m).
    pub fn pick(&self, want: f64) -> Result<usize, String> {
        if !want.is_finite() {
            return Err(format!("{want} is not a finite number"));
        }
        let (lo, hi) = self.bounds();
        let tol = 1e-9 * (hi - lo).abs().max(1.0);
        if want < lo - tol || want > hi + tol {
            return Err(format!(
                "{} m is outside the grid's z range {}; give a value in that range",
                h(want),
                self.describe()
            ));
        }
        let mut best = 0;
        for (k, z) in self.z.iter().enumerate() {
            if (z - want).abs() < (self.z[best] - want).abs() {
                best = k;
            }
        }
        Ok(best)
    }

    /// The middle value (the lower of two middles).
    pub fn middle(&self) -> usize {
        self.len().saturating_sub(1) / 2
    }

    /// `k` positions spread evenly from the first value to the last (all when k ≥ len;
    /// the middle one when k = 1).
    pub fn evenly(&self, k: usize) -> Vec<usize> {
        let n = self.len();
        if k >= n {
            return (0..n).collect();
        }
        if k <= 1 {
            return vec![self.middle()];
        }
        (0..k)
            .map(|i| ((i * (n - 1)) as f64 / (k - 1) as f64).round() as usize)
            .collect()
    }

    /// The positions of `values` (each the nearest grid value), or why not: a value
    /// outside the range, or two values naming the same slice.
    pub fn pick_all(&self, values: &[f64]) -> Result<Vec<usize>, String> {
        let mut out: Vec<usize> = Vec::with_capacity(values.len());
        for (k, &v) in values.iter().enumerate() {
            let p = self.pick(v)?;
            if let Some(j) = out.iter().position(|&q| q == p) {
                return Err(format!(
                    "{} and {} both pick the slice z = {} m; give each slice once",
                    h(values[j]),
                    h(values[k]),
                    h(self.z[p])
                ));
            }
            out.push(p);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_nearest_middle_and_evenly() {
        let g = ZGrid::from_axis(0.2, 0.2, 9);
        assert_eq!(g.middle(), 4);
        assert_eq!(g.pick(1.0).unwrap(), 4);
        assert_eq!(g.pick(1.09).unwrap(), 4);
        assert_eq!(g.pick(1.11).unwrap(), 5);
        assert_eq!(g.pick(0.2).unwrap(), 0);
        assert_eq!(g.pick(1.8).unwrap(), 8);
        let e = g.pick(1.9).unwrap_err();
        assert!(e.contains("0.2 to 1.8 m (9 values, step 0.2 m)"), "{e}");
        assert!(g.pick(0.1).is_err());
        assert!(g.pick(f64::NAN).is_err());
        assert_eq!(g.evenly(3), vec![0, 4, 8]);
        assert_eq!(g.evenly(9), (0..9).collect::<Vec<_>>());
        assert_eq!(g.evenly(20).len(), 9);
        assert_eq!(g.evenly(1), vec![4]);
        assert_eq!(g.evenly(4), vec![0, 3, 5, 8]);
        assert_eq!(ZGrid::from_axis(0.0, 1.0, 4).middle(), 1);
        assert_eq!(g.pick_all(&[0.2, 1.8]).unwrap(), vec![0, 8]);
        let e = g.pick_all(&[1.0, 1.01]).unwrap_err();
        assert!(e.contains("both pick the slice z = 1 m"), "{e}");
    }
}
