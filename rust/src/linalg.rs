//! The linear algebra of the Newton iterations: the periodic model's 3×3 solve, and the
//! general model's inverse Jacobian (from differences, then Broyden-updated in place).

use nalgebra::{DMatrix, Matrix3, Vector3};

/// The inverse of an approximate Jacobian, carried along a general-model run (and from one
/// point of a sweep's line to the next) and updated by Broyden's rank-one formula.
pub type JacobianInverse = DMatrix<f64>;

/// x with J x = f for a 3×3 J: Gaussian elimination with partial pivoting, written out
/// (nalgebra's general LU costs ~4× as much here, where it runs once a Newton step); None
/// where J is singular or not finite.
pub fn solve3(j: &Matrix3<f64>, f: &Vector3<f64>) -> Option<Vector3<f64>> {
    let mut a = [
        [j[(0, 0)], j[(0, 1)], j[(0, 2)], f[0]],
        [j[(1, 0)], j[(1, 1)], j[(1, 2)], f[1]],
        [j[(2, 0)], j[(2, 1)], j[(2, 2)], f[2]],
    ];
    // the pivot of column c: the largest entry at or below row c, swapped up
    fn pivot(a: &mut [[f64; 4]; 3], c: usize) -> Option<f64> {
        let mut p = c;
        for r in c + 1..3 {
            if a[r][c].abs() > a[p][c].abs() {
                p = r;
            }
        }
        a.swap(c, p);
        let v = a[c][c];
        (v != 0.0 && v.is_finite()).then_some(v)
    }
    // row r less m times row c (columns c.. only)
    fn eliminate(a: &mut [[f64; 4]; 3], r: usize, c: usize, m: f64) {
        let rc = a[c];
        let row = &mut a[r];
        for k in c..4 {
            row[k] -= m * rc[k];
        }
    }
    let p0 = pivot(&mut a, 0)?;
    let (m1, m2) = (a[1][0] / p0, a[2][0] / p0);
    eliminate(&mut a, 1, 0, m1);
    eliminate(&mut a, 2, 0, m2);
    let p1 = pivot(&mut a, 1)?;
    let m = a[2][1] / p1;
    eliminate(&mut a, 2, 1, m);
    let p2 = pivot(&mut a, 2)?;
    let x2 = a[2][3] / p2;
    let x1 = (a[1][3] - a[1][2] * x2) / p1;
    let x0 = (a[0][3] - a[0][1] * x1 - a[0][2] * x2) / p0;
    let x = Vector3::new(x0, x1, x2);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The inverse of a square matrix by Gauss–Jordan elimination with partial pivoting, on
/// contiguous rows (the inner loops vectorize: ~4× fewer instructions than the generic
/// column-major inverse at the general model's 5N − 2 unknowns). None if singular.
pub fn invert(a: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if n != a.ncols() {
        return None;
    }
    let w = 2 * n;
    // [A | I], row-major
    let mut m = vec![0.0; n * w];
    for i in 0..n {
        for j in 0..n {
            m[i * w + j] = a[(i, j)];
        }
        m[i * w + n + i] = 1.0;
    }
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| m[x * w + c].abs().total_cmp(&m[y * w + c].abs()))
            .unwrap_or(c);
        let piv = m[p * w + c];
        if piv == 0.0 || !piv.is_finite() {
            return None;
        }
        if p != c {
            for j in 0..w {
                m.swap(p * w + j, c * w + j);
            }
        }
        let inv_piv = 1.0 / piv;
        for v in &mut m[c * w + c..(c + 1) * w] {
            *v *= inv_piv;
        }
        // the columns left of c are eliminated already: only c .. 2n change
        let (lo, hi) = (c, w);
        let (before, rest) = m.split_at_mut(c * w);
        let (pivot_row, after) = rest.split_at_mut(w);
        let pivot = &pivot_row[lo..hi];
        let eliminate = |row: &mut [f64]| {
            let f = row[c];
            if f != 0.0 {
                let dst = &mut row[lo..hi];
                let len = dst.len();
                // equal lengths, known to the compiler: the loop vectorizes
                for (x, &y) in dst.iter_mut().zip(&pivot[..len]) {
                    *x -= f * y;
                }
            }
        };
        before.chunks_exact_mut(w).for_each(eliminate);
        after.chunks_exact_mut(w).for_each(eliminate);
    }
    let mut out = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            out[(i, j)] = m[i * w + n + j];
        }
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 3×3 solve against nalgebra's LU on random and badly scaled systems, and None
    /// for a singular one.
    #[test]
    fn solve3_matches_lu() {
        let mut u = crate::testing::uniform(7);
        let mut rnd = || u() - 0.5;
        for i in 0..200 {
            let scale = 10f64.powi(i % 7 - 3);
            let j = Matrix3::from_fn(|_, c| rnd() * if c == 1 { scale } else { 1.0 });
            let f = Vector3::new(rnd(), rnd(), rnd());
            let want = j.lu().solve(&f).unwrap();
            let got = solve3(&j, &f).unwrap();
            assert!(
                (got - want).amax() <= 1e-10 * want.amax(),
                "{got} vs {want}"
            );
            assert!((j * got - f).amax() < 1e-12);
        }
        let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert!(solve3(&singular, &Vector3::new(1.0, 1.0, 1.0)).is_none());
    }

    #[test]
    fn invert_matches_the_generic_inverse_and_refuses_singular_matrices() {
        // deterministic, well-conditioned but pivoting-heavy matrices of the model's sizes
        for n in [1usize, 2, 5, 13, 33] {
            let a = DMatrix::from_fn(n, n, |i, j| {
                let x = ((i * 7 + j * 13 + 3) % 17) as f64 / 17.0 - 0.5;
                x + if (i + 3) % n == j { 2.0 } else { 0.0 }
            });
            let ours = invert(a.clone()).unwrap();
            let theirs = a.clone().try_inverse().unwrap();
            let err = (&ours - &theirs).abs().max();
            assert!(err <= 1e-12 * theirs.abs().max(), "n = {n}: {err:e}");
            let id = &a * &ours - DMatrix::identity(n, n);
            assert!(id.abs().max() <= 1e-12, "n = {n}");
        }
        let mut s = DMatrix::identity(4, 4);
        s.set_row(2, &s.row(1).clone_owned());
        assert!(invert(s).is_none());
        assert!(invert(DMatrix::zeros(3, 2)).is_none());
    }
}
