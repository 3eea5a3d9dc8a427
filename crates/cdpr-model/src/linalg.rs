//! Small fixed-size linear algebra for the pose kernel (no allocation).
use super::robot::MAX_CABLES;

/// Column vector of length ≤ MAX_CABLES.
pub(crate) type Col = [f64; MAX_CABLES];

#[inline]
pub(crate) fn dot(a: &Col, b: &Col, n: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        s += a[i] * b[i];
    }
    s
}

/// `a -= f * b` on the first n entries.
#[inline]
pub(crate) fn axpy(a: &mut Col, f: f64, b: &Col, n: usize) {
    for i in 0..n {
        a[i] -= f * b[i];
    }
}

/// Solves the SPD system `a x = b` of size `m ≤ M` by Cholesky; `None` if not SPD or if
/// a pivot falls below 1e-20 of its diagonal entry (rank lost to round-off).
pub(crate) fn cholesky_solve<const M: usize>(
    a: &[[f64; M]; M],
    b: &[f64; M],
    m: usize,
) -> Option<[f64; M]> {
    let mut l = [[0.0f64; M]; M];
    for i in 0..m {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s <= 1e-20 * a[i][i].abs() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; M];
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0f64; M];
    for i in (0..m).rev() {
        let mut s = y[i];
        for k in i + 1..m {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some(x)
}

/// Solves the square system `a x = b` (size ≤ MAX_CABLES) by Gaussian elimination with partial
/// pivoting; `None` when (numerically) singular.
pub(crate) fn gauss_solve(
    a: &mut [[f64; MAX_CABLES]; MAX_CABLES],
    b: &mut [f64; MAX_CABLES],
    n: usize,
) -> Option<[f64; MAX_CABLES]> {
    let mut scale = 0.0f64;
    for row in a.iter().take(n) {
        for v in row.iter().take(n) {
            scale = scale.max(v.abs());
        }
    }
    if scale == 0.0 {
        return None;
    }
    for c in 0..n {
        let mut p = c;
        for r in c + 1..n {
            if a[r][c].abs() > a[p][c].abs() {
                p = r;
            }
        }
        if a[p][c].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; MAX_CABLES];
    for c in (0..n).rev() {
        let mut s = b[c];
        for k in c + 1..n {
            s -= a[c][k] * x[k];
        }
        x[c] = s / a[c][c];
    }
    Some(x)
}

/// Eigenvalues `(λ_min, λ_max)` of the symmetric 2×2 matrix `[[a, b], [b, c]]`.
#[inline]
pub(crate) fn sym2_eigenvalues(a: f64, b: f64, c: f64) -> (f64, f64) {
    let mean = 0.5 * (a + c);
    let half = 0.5 * (a - c);
    let rad = (half * half + b * b).sqrt();
    (mean - rad, mean + rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_matches_known_solution() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += a[i][j] * x[j];
            }
        }
        let got = cholesky_solve(&a, &b, 3).unwrap();
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14, "abs tol 1e-14");
        }
        assert!(cholesky_solve(&[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0; 3]], &b, 2).is_none());
    }

    #[test]
    fn gauss_solves_and_detects_singular() {
        let mut a = [[0.0; MAX_CABLES]; MAX_CABLES];
        a[0][0] = 0.0;
        a[0][1] = 2.0;
        a[1][0] = 3.0;
        a[1][1] = 1.0;
        let mut b = [0.0; MAX_CABLES];
        b[0] = 4.0;
        b[1] = 5.0;
        let x = gauss_solve(&mut a.clone(), &mut b.clone(), 2).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-14 && (x[1] - 2.0).abs() < 1e-14,
            "abs tol 1e-14"
        );
        a[1][0] = 0.0;
        a[1][1] = 4.0;
        assert!(gauss_solve(&mut a, &mut b, 2).is_none());
    }

    #[test]
    fn sym2_eigenvalues_match_trace_and_det() {
        let (l1, l2) = sym2_eigenvalues(5.0, 2.0, 1.0);
        assert!((l1 + l2 - 6.0).abs() < 1e-12, "abs tol 1e-12");
        assert!((l1 * l2 - 1.0).abs() < 1e-12, "abs tol 1e-12");
        assert!(l1 <= l2);
    }
}
