//! The one "top jobs" rule of the lake, shared by the sweep summary ([`LakeDir::top_by`])
//! and `cdpr query --by COL --top N` (its arrow-rs fast path and its polars path):
//!
//! - by value, descending (ascending when asked), numbers in numeric order (-0.0 = 0.0);
//! - NaN and null after every number, in either direction (never ranked above a number);
//! - ties (equal values, and NaN or null rows among themselves) by ascending job_id.
//!
//! [`LakeDir::top_by`]: super::LakeDir::top_by
use std::cmp::Ordering;

/// A sort value as an unsigned code in the value's numeric order; `None` for null and NaN.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RankKey(Option<u64>);

impl RankKey {
    /// Null (and NaN): after every number.
    pub const NULL: RankKey = RankKey(None);

    /// A float; NaN is [`RankKey::NULL`], -0.0 equals 0.0.
    pub fn f64(v: f64) -> RankKey {
        if v.is_nan() {
            return RankKey::NULL;
        }
        let v = if v == 0.0 { 0.0 } else { v };
        // The IEEE bits flipped into unsigned order.
        let b = v.to_bits();
        RankKey(Some(if b >> 63 == 1 { !b } else { b | 1 << 63 }))
    }
    pub fn i64(v: i64) -> RankKey {
        RankKey(Some((v as u64) ^ 1 << 63))
    }
    pub fn u64(v: u64) -> RankKey {
        RankKey(Some(v))
    }
}

/// One row to rank: its sort value, its job id and where it is (index of its file, row
/// in the file; the last tie-break, for rows of equal job id).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ranked {
    pub key: RankKey,
    pub job_id: u64,
    pub file: usize,
    pub row: u64,
}

/// The order of the module's rule: `Less` when `a` ranks before `b`.
#[inline]
pub fn rank_cmp(a: &Ranked, b: &Ranked, descending: bool) -> Ordering {
    let by_value = match (a.key.0, b.key.0) {
        (Some(x), Some(y)) if descending => y.cmp(&x),
        (Some(x), Some(y)) => x.cmp(&y),
        (None, None) => Ordering::Equal,
        (None, Some(_)) => Ordering::Greater,
        (Some(_), None) => Ordering::Less,
    };
    by_value
        .then(a.job_id.cmp(&b.job_id))
        .then((a.file, a.row).cmp(&(b.file, b.row)))
}

/// The best `k` rows of a stream under [`rank_cmp`], each with a payload `P`, in amortised
/// O(1) per row: the list is cut back to `k` (by a selection, not a sort) whenever it
/// reaches its capacity, and after a cut a row worse than the `k`-th kept one is dropped
/// at once.
pub struct TopK<P = ()> {
    k: usize,
    cap: usize,
    descending: bool,
    v: Vec<(Ranked, P)>,
    /// The worst kept row after the last cut: `k` kept rows rank before it, so nothing
    /// ranking after it can make the top `k`.
    worst: Option<Ranked>,
}

impl<P: Copy> TopK<P> {
    pub fn new(k: usize, descending: bool) -> TopK<P> {
        let cap = (2 * k).max(1024);
        TopK {
            k,
            cap,
            descending,
            v: Vec::with_capacity(cap.min(1 << 16)),
            worst: None,
        }
    }
    #[inline]
    pub fn push(&mut self, r: Ranked, payload: P) {
        if let Some(w) = &self.worst
            && rank_cmp(&r, w, self.descending) != Ordering::Less
        {
            return;
        }
        self.v.push((r, payload));
        if self.v.len() >= self.cap {
            self.cut();
        }
    }
    fn cut(&mut self) {
        let d = self.descending;
        if self.v.len() > self.k {
            if self.k == 0 {
                self.v.clear();
                return;
            }
            self.v
                .select_nth_unstable_by(self.k - 1, |a, b| rank_cmp(&a.0, &b.0, d));
            self.v.truncate(self.k);
            self.worst = Some(self.v[self.k - 1].0);
        }
    }
    /// The kept rows, best first (at most `k`: fewer when the stream was shorter).
    pub fn finish(mut self) -> Vec<(Ranked, P)> {
        self.cut();
        let d = self.descending;
        self.v.sort_by(|a, b| rank_cmp(&a.0, &b.0, d));
        self.v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(key: RankKey, job_id: u64) -> Ranked {
        Ranked {
            key,
            job_id,
            file: 0,
            row: job_id,
        }
    }

    /// The codes keep the numbers' order across signs, infinities and integer widths.
    #[test]
    fn codes_are_ordered() {
        let f = [
            f64::NEG_INFINITY,
            -1e300,
            -1.5,
            -1e-300,
            0.0,
            1e-300,
            2.0,
            f64::INFINITY,
        ];
        for w in f.windows(2) {
            assert!(RankKey::f64(w[0]).0 < RankKey::f64(w[1]).0, "{w:?}");
        }
        assert_eq!(RankKey::f64(-0.0), RankKey::f64(0.0));
        assert_eq!(RankKey::f64(f64::NAN), RankKey::NULL);
        assert_eq!(RankKey::f64(-f64::NAN), RankKey::NULL);
        let i = [i64::MIN, -3, -1, 0, 1, i64::MAX];
        for w in i.windows(2) {
            assert!(RankKey::i64(w[0]).0 < RankKey::i64(w[1]).0, "{w:?}");
        }
        assert!(RankKey::u64(u64::MAX - 1).0 < RankKey::u64(u64::MAX).0);
    }

    /// Ties by ascending job_id (whatever the stream order), NaN and null after every
    /// number in both directions and tied among themselves, k from 0 to past the rows.
    #[test]
    fn ties_nan_null_and_k_past_the_rows() {
        let rows = [
            r(RankKey::f64(1.0), 9),
            r(RankKey::NULL, 0),
            r(RankKey::f64(f64::NAN), 2),
            r(RankKey::f64(2.0), 7),
            r(RankKey::f64(1.0), 3),
            r(RankKey::f64(-0.0), 6),
            r(RankKey::f64(0.0), 1),
            r(RankKey::f64(f64::NEG_INFINITY), 8),
        ];
        let run = |desc: bool, k: usize| -> Vec<u64> {
            let mut t = TopK::new(k, desc);
            for x in &rows {
                t.push(*x, ());
            }
            t.finish().iter().map(|(x, ())| x.job_id).collect()
        };
        // Descending: 2, the 1.0s by job id, the zeros by job id, -inf, then NaN/null.
        assert_eq!(run(true, 8), vec![7, 3, 9, 1, 6, 8, 0, 2]);
        // Ascending: -inf, zeros, the 1.0s, 2, then NaN/null (never before a number).
        assert_eq!(run(false, 8), vec![8, 1, 6, 3, 9, 7, 0, 2]);
        for k in 0..=8 {
            assert_eq!(run(true, k), run(true, 8)[..k].to_vec(), "k = {k}");
            assert_eq!(run(false, k), run(false, 8)[..k].to_vec(), "k = {k}");
        }
        // k larger than the rows: every row, in order.
        assert_eq!(run(true, 100), run(true, 8));
        // The capacity cut (2k, at least 1024) keeps the same answer on a long stream.
        let mut t = TopK::new(3, true);
        for id in (0..5000u64).rev() {
            t.push(r(RankKey::f64((id % 7) as f64), id), id);
        }
        let got: Vec<u64> = t.finish().iter().map(|(_, p)| *p).collect();
        assert_eq!(got, vec![6, 13, 20]);
    }
}
