//! The linear algebra of the Newton iterations: the periodic model's 3×3 solve, and the
//! general model's inverse Jacobian (from differences, then Broyden-updated in place).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// The inverse of an approximate Jacobian, carried along a general-model run (and from one
/// point of a sweep's line to the next): a fresh Jacobian's factorization and the Broyden
/// updates since, in product form ([`Factored`]), or an explicit inverse, updated in place
/// (a factorization becomes one after [`PRODUCT_UPDATES`] updates).
#[derive(Clone, Debug)]
pub enum JacobianInverse {
    Dense(DMatrix<f64>),
    Factored(Box<Factored>),
}

/// The most Broyden updates a factorization carries in product form before it is made
/// explicit (each adds two vector operations to every solve with it; the explicit inverse
/// costs about as much as twenty solves). Measured: 4 / 8 / 16 / 32 within 3 % of each
/// other on memory and cold general solves; sweeps' lines, which carry it from point to
/// point, fastest at 4–8 (by 0.4 %).
pub const PRODUCT_UPDATES: usize = 16;

/// A factorized Jacobian J₀ and the Broyden updates since, in product form:
/// H = (I + u_k s_kᵀ) ⋯ (I + u_1 s_1ᵀ) J₀⁻¹, each factor one update
/// H₊ = H + (s − H Δf)(sᵀ H) / (sᵀ H Δf) = (I + u sᵀ) H with u = (s − H Δf) / (sᵀ H Δf).
/// An update costs one solve, not the explicit inverse and its rank-one updates.
#[derive(Clone, Debug)]
pub struct Factored {
    lu: BorderedLu,
    /// (u_i, s_i), oldest first
    updates: Vec<(DVector<f64>, DVector<f64>)>,
}

impl Factored {
    /// H f; None where not finite.
    fn solve(&self, f: &DVector<f64>) -> Option<DVector<f64>> {
        let mut x = self.lu.solve(f)?;
        for (u, s) in &self.updates {
            x.axpy(s.dot(&x), u, 1.0);
        }
        x.as_slice().iter().all(|v| v.is_finite()).then_some(x)
    }

    /// H explicit: J₀⁻¹ from the factors, each update applied as its rank-one change.
    fn explicit(&self) -> Option<DMatrix<f64>> {
        let mut h = self.lu.inverse()?;
        for (u, s) in &self.updates {
            let row = h.tr_mul(s);
            h.ger(1.0, u, &row, 1.0);
        }
        h.as_slice().iter().all(|v| v.is_finite()).then_some(h)
    }
}

impl JacobianInverse {
    /// A fresh factorization, no updates.
    pub fn factored(lu: BorderedLu) -> Self {
        JacobianInverse::Factored(Box::new(Factored {
            lu,
            updates: Vec::new(),
        }))
    }

    /// J⁻¹ f; None where not finite.
    pub fn apply(&self, f: &DVector<f64>) -> Option<DVector<f64>> {
        match self {
            JacobianInverse::Dense(h) => {
                let x = h * f;
                x.as_slice().iter().all(|v| v.is_finite()).then_some(x)
            }
            JacobianInverse::Factored(fa) => fa.solve(f),
        }
    }

    /// Broyden's update of the inverse after the step `s` changed the residuals by `df`
    /// (Sherman–Morrison): H += (s − H Δf)(sᵀ H) / (sᵀ H Δf) — one more factor of a
    /// factorization's product form, or in place on an explicit inverse (a factorization
    /// with [`PRODUCT_UPDATES`] made explicit first; left as it is where that fails).
    pub fn broyden_update(&mut self, s: &DVector<f64>, df: &DVector<f64>) {
        if let JacobianInverse::Factored(fa) = self {
            if fa.updates.len() < PRODUCT_UPDATES {
                let Some(h_df) = fa.solve(df) else {
                    return;
                };
                let denom = s.dot(&h_df);
                if denom.abs() > 1e-300 && denom.is_finite() {
                    fa.updates.push(((s - h_df) / denom, s.clone()));
                }
                return;
            }
            match fa.explicit() {
                Some(h) => *self = JacobianInverse::Dense(h),
                None => return,
            }
        }
        let JacobianInverse::Dense(h) = self else {
            return;
        };
        let h_df = &*h * df;
        let denom = s.dot(&h_df);
        if denom.abs() > 1e-300 && denom.is_finite() {
            let row = h.tr_mul(s);
            h.ger(1.0 / denom, &(s - &h_df), &row, 1.0);
        }
    }
}

/// A matrix's nonzero triples, group by group: (index, three values). P = A⁻¹B is kept by
/// blocks (block b's entries (j, v): column j of the border, v = P[3b .. 3b + 3, j]), C by
/// border rows (row i's entries (b, c): c = C[i, 3b .. 3b + 3]); a span's rows see three of
/// the border's columns, a border row the blocks of the spans it touches.
#[derive(Clone, Debug)]
struct Triples {
    entries: Vec<(usize, [f64; 3])>,
    /// where each group's entries start (one more than the groups so far)
    start: Vec<usize>,
}

impl Triples {
    /// No groups yet, room for `groups` groups of `entries` entries in all.
    fn with_capacity(groups: usize, entries: usize) -> Self {
        let mut start = Vec::with_capacity(groups + 1);
        start.push(0);
        Triples {
            entries: Vec::with_capacity(entries),
            start,
        }
    }

    /// Closes the group of the entries pushed since the last.
    fn close(&mut self) {
        self.start.push(self.entries.len());
    }

    fn group(&self, i: usize) -> &[(usize, [f64; 3])] {
        &self.entries[self.start[i]..self.start[i + 1]]
    }

    /// P dense, row-major: 3 rows a group, `width` columns.
    fn dense_by_blocks(&self, width: usize) -> Vec<f64> {
        let groups = self.start.len() - 1;
        let mut out = vec![0.0; 3 * groups * width];
        for b in 0..groups {
            for &(j, v) in self.group(b) {
                for (k, &x) in v.iter().enumerate() {
                    out[(3 * b + k) * width + j] = x;
                }
            }
        }
        out
    }

    /// C dense, row-major: a row a group, `width` columns.
    fn dense_by_rows(&self, width: usize) -> Vec<f64> {
        let groups = self.start.len() - 1;
        let mut out = vec![0.0; groups * width];
        for (i, orow) in out.chunks_exact_mut(width).enumerate() {
            for &(b, c) in self.group(i) {
                orow[3 * b..3 * b + 3].copy_from_slice(&c);
            }
        }
        out
    }
}

/// The LU factors of a small dense matrix (the bordered factorization's Schur complement,
/// of order ~15), row-major, by Gaussian elimination with partial pivoting: PA = LU with L
/// unit lower triangular, both kept in one array. It factors S in the row-major array S is
/// built in and solves a right-hand side given in its pivots' order, without the copies
/// nalgebra's LU would take.
#[derive(Clone, Debug)]
struct SmallLu {
    n: usize,
    lu: Vec<f64>,
    /// row i of PA is row `perm[i]` of A
    perm: Vec<usize>,
}

impl SmallLu {
    /// The factors of the n × n matrix `a` (row-major); None where a pivot is zero or any
    /// factor is not finite.
    fn new(mut a: Vec<f64>, n: usize) -> Option<Self> {
        if a.len() != n * n {
            return None;
        }
        let mut perm: Vec<usize> = (0..n).collect();
        for c in 0..n {
            // the largest |entry| of column c at or below the diagonal (NaN: not finite)
            let (mut p, mut piv) = (c, a[c * n + c]);
            for r in c + 1..n {
                let v = a[r * n + c];
                if v.abs() > piv.abs() || v.is_nan() {
                    (p, piv) = (r, v);
                }
            }
            if piv == 0.0 || !piv.is_finite() {
                return None;
            }
            if p != c {
                perm.swap(p, c);
                let (top, bottom) = a.split_at_mut(p * n);
                top[c * n..(c + 1) * n].swap_with_slice(&mut bottom[..n]);
            }
            let (upper, lower) = a.split_at_mut((c + 1) * n);
            let pivot_row = &upper[c * n + c + 1..(c + 1) * n];
            for row in lower.chunks_exact_mut(n) {
                let f = row[c] / piv;
                row[c] = f;
                if f != 0.0 {
                    for (x, &y) in row[c + 1..].iter_mut().zip(pivot_row) {
                        *x -= f * y;
                    }
                }
            }
        }
        a.iter()
            .all(|v| v.is_finite())
            .then_some(SmallLu { n, lu: a, perm })
    }

    /// b ← A⁻¹ b (b of length n).
    fn solve_mut(&self, b: &mut [f64]) {
        let pb: Vec<f64> = self.perm.iter().map(|&i| b[i]).collect();
        b.copy_from_slice(&pb);
        self.solve_permuted_mut(b);
    }

    /// b ← A⁻¹ b for b given in the pivots' order (entry i of b is entry `perm[i]` of the
    /// right-hand side): no copy.
    fn solve_permuted_mut(&self, b: &mut [f64]) {
        let n = self.n;
        for i in 1..n {
            let row = &self.lu[i * n..i * n + i];
            let s: f64 = row.iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
            b[i] -= s;
        }
        for i in (0..n).rev() {
            let row = &self.lu[i * n..(i + 1) * n];
            let s: f64 = row[i + 1..]
                .iter()
                .zip(&b[i + 1..])
                .map(|(u, x)| u * x)
                .sum();
            b[i] = (b[i] - s) / row[i];
        }
    }

    /// A⁻¹, row-major; None where not finite.
    fn inverse(&self) -> Option<Vec<f64>> {
        let n = self.n;
        // column j of A⁻¹ solves A x = e_j; written into row j of the transpose
        let mut t = vec![0.0; n * n];
        for (j, col) in t.chunks_exact_mut(n).enumerate() {
            col[j] = 1.0;
            self.solve_mut(col);
        }
        let mut out = vec![0.0; n * n];
        for (j, col) in t.chunks_exact(n).enumerate() {
            for (i, &v) in col.iter().enumerate() {
                out[i * n + j] = v;
            }
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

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
    // row-major
    let rows = a.transpose().as_slice().to_vec();
    let inv = invert_rows(rows, n)?;
    // (row-major inverse: its transpose read column-major)
    Some(DMatrix::from_vec(n, n, inv).transpose())
}

/// The inverse of the n × n matrix `a` given and returned row-major, by Gauss–Jordan
/// elimination with partial pivoting ([`invert`]). None if singular or not finite.
fn invert_rows(a: Vec<f64>, n: usize) -> Option<Vec<f64>> {
    let w = 2 * n;
    // [A | I], row-major
    let mut m = vec![0.0; n * w];
    for (i, row) in a.chunks_exact(n).enumerate() {
        m[i * w..i * w + n].copy_from_slice(row);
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
    let mut out = vec![0.0; n * n];
    for (o, row) in out.chunks_exact_mut(n).zip(m.chunks_exact(w)) {
        o.copy_from_slice(&row[n..]);
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// max |(A x)_i − 1| for a column-major square A (a factorization's check on one vector),
/// by columns over slices.
fn residual_of_ones(a: &DMatrix<f64>, x: &DVector<f64>) -> f64 {
    let n = a.nrows();
    let mut ax = vec![-1.0; n];
    for (col, &xc) in a.as_slice().chunks_exact(n).zip(x.as_slice()) {
        for (o, &v) in ax.iter_mut().zip(col) {
            *o += v * xc;
        }
    }
    // (NaN where any is: a check that cannot pass)
    ax.iter()
        .map(|v| v.abs())
        .fold(0.0, |m, v| if v > m || v.is_nan() { v } else { m })
}

/// A 3 × 3 block of a matrix: its three rows and its three columns.
pub type Block = ([usize; 3], [usize; 3]);

/// A factorization of a square matrix whose rows and columns split into 3 × 3 blocks along
/// a block diagonal and a border: `blocks[b] = (rows, cols)` names block b's three rows and
/// three columns; the rows of a block are zero in every other block's columns, and the
/// remaining rows and columns (the border, as many of each) are dense. With A the block
/// diagonal, B, C the border's columns and rows and D their crossing, A⁻¹ block by block and
/// the Schur complement S = D − C A⁻¹ B give
///
/// ```text
///     J⁻¹ = [ A⁻¹ + A⁻¹B S⁻¹ C A⁻¹    −A⁻¹B S⁻¹ ]
///           [ −S⁻¹ C A⁻¹               S⁻¹      ]
/// ```
///
/// (in the blocks' and border's order). The general model's Jacobian is so made: each
/// span's two tangencies and extent depend on its angles and ω and on no other span's. The
/// blocks are pivoted only within themselves: a factorization is checked on one vector.
/// It keeps the blocks' inverses, P = A⁻¹ B, the border's rows C and the LU factors of S;
/// J x = f by x_G = S⁻¹ (f_G − C A⁻¹ f_L), x_L = A⁻¹ f_L − P x_G.
/// P and C are kept by their nonzero entries (a span's rows see only its own sinkages and
/// one more border unknown): a solve costs a few hundred products at 33 unknowns, fewer
/// than one product with the explicit inverse. The matrix is kept:
/// [`BorderedLu::inverse`] gives the explicit inverse where one is needed (Broyden's update
/// after [`PRODUCT_UPDATES`]).
#[derive(Clone, Debug)]
pub struct BorderedLu {
    jac: DMatrix<f64>,
    blocks: Vec<Block>,
    gr: Vec<usize>,
    gc: Vec<usize>,
    ai: Vec<Matrix3<f64>>,
    /// P = A⁻¹ B by its nonzero columns, block by block (3 · blocks rows, the border's
    /// columns)
    p: Triples,
    /// C by its nonzero blocks, row by row (border rows, 3 · blocks columns)
    c: Triples,
    /// the LU factors of S
    s: SmallLu,
}

impl BorderedLu {
    /// The factorization of `a` with `blocks` (the structure above); `a` back
    /// where it is not so structured, a block or S is singular, or a solve checked on one
    /// vector (J x = 1) misses by more than 1e-9.
    pub fn new(a: DMatrix<f64>, blocks: &[Block]) -> Result<Self, DMatrix<f64>> {
        match Self::factor(&a, blocks) {
            Some(parts) => {
                let lu = Self { jac: a, ..parts };
                let n = lu.jac.nrows();
                let ones = DVector::from_element(n, 1.0);
                match lu.solve(&ones) {
                    Some(x) if residual_of_ones(&lu.jac, &x) <= 1e-9 => Ok(lu),
                    _ => Err(lu.jac),
                }
            }
            None => Err(a),
        }
    }

    /// [`BorderedLu::new`]'s factors (the matrix itself left empty); None where `a` is not
    /// so structured or a block or S is singular.
    fn factor(a: &DMatrix<f64>, blocks: &[Block]) -> Option<Self> {
        let n = a.nrows();
        if n != a.ncols() {
            return None;
        }
        // the rows and columns in a block (each in one at most); the rest is the border
        let mut in_rows = vec![false; n];
        let mut in_cols = vec![false; n];
        for (rows, cols) in blocks {
            for k in 0..3 {
                if rows[k] >= n || cols[k] >= n || in_rows[rows[k]] || in_cols[cols[k]] {
                    return None;
                }
                in_rows[rows[k]] = true;
                in_cols[cols[k]] = true;
            }
        }
        let border = |inside: &[bool]| {
            let mut v = Vec::with_capacity(n);
            v.extend((0..n).filter(|&i| !inside[i]));
            v
        };
        let (gr, gc) = (border(&in_rows), border(&in_cols));
        let g = gr.len();
        if gc.len() != g {
            return None;
        }
        // (column-major: column c is av[c n .. (c + 1) n])
        let av = a.as_slice();
        // a block's rows are zero in every other block's columns
        for (o, (_, cols)) in blocks.iter().enumerate() {
            for &c in cols {
                let col = &av[c * n..(c + 1) * n];
                for (b, (rows, _)) in blocks.iter().enumerate() {
                    if b != o && (col[rows[0]] != 0.0 || col[rows[1]] != 0.0 || col[rows[2]] != 0.0)
                    {
                        return None;
                    }
                }
            }
        }
        // P = A⁻¹ B block by block: a block's rows see the border columns its B has
        // nonzeros in
        let mut ai = Vec::with_capacity(blocks.len());
        let mut p = Triples::with_capacity(blocks.len(), 4 * blocks.len());
        for (rows, cols) in blocks {
            let inv = Matrix3::from_fn(|i, j| av[cols[j] * n + rows[i]]).try_inverse()?;
            for (jj, &c) in gc.iter().enumerate() {
                let col = &av[c * n..(c + 1) * n];
                let v = Vector3::new(col[rows[0]], col[rows[1]], col[rows[2]]);
                if v != Vector3::zeros() {
                    let w = inv * v;
                    p.entries.push((jj, [w[0], w[1], w[2]]));
                }
            }
            p.close();
            ai.push(inv);
        }
        // C row by row, and S = D − C P (row-major)
        let mut c = Triples::with_capacity(g, 4 * g);
        let mut s = vec![0.0; g * g];
        for (&r, s_row) in gr.iter().zip(s.chunks_exact_mut(g)) {
            for (x, &col) in s_row.iter_mut().zip(&gc) {
                *x = av[col * n + r];
            }
            for (b, (_, cols)) in blocks.iter().enumerate() {
                let cb = [
                    av[cols[0] * n + r],
                    av[cols[1] * n + r],
                    av[cols[2] * n + r],
                ];
                if cb != [0.0; 3] {
                    c.entries.push((b, cb));
                    for &(jj, v) in p.group(b) {
                        s_row[jj] -= cb[0] * v[0] + cb[1] * v[1] + cb[2] * v[2];
                    }
                }
            }
            c.close();
        }
        Some(Self {
            jac: DMatrix::zeros(0, 0),
            blocks: blocks.to_vec(),
            gr,
            gc,
            ai,
            p,
            c,
            s: SmallLu::new(s, g)?,
        })
    }

    /// x with J x = f; None where not finite (C and P by their nonzero entries: a span's
    /// rows see few of the border's unknowns, ~5 × fewer operations than dense products).
    pub fn solve(&self, f: &DVector<f64>) -> Option<DVector<f64>> {
        let nl = 3 * self.blocks.len();
        let fv = f.as_slice();
        // w = A⁻¹ f_L
        let mut w = vec![0.0; nl];
        for ((rows, _), (ai, wb)) in self
            .blocks
            .iter()
            .zip(self.ai.iter().zip(w.chunks_exact_mut(3)))
        {
            let v = ai * Vector3::new(fv[rows[0]], fv[rows[1]], fv[rows[2]]);
            wb.copy_from_slice(v.as_slice());
        }
        // S x_G = f_G − C w
        // (in the order of S's pivots)
        let mut xg: Vec<f64> = self
            .s
            .perm
            .iter()
            .map(|&i| {
                let cw: f64 = self
                    .c
                    .group(i)
                    .iter()
                    .map(|&(b, c)| c[0] * w[3 * b] + c[1] * w[3 * b + 1] + c[2] * w[3 * b + 2])
                    .sum();
                fv[self.gr[i]] - cw
            })
            .collect();
        self.s.solve_permuted_mut(&mut xg);
        // x_L = w − P x_G
        let mut x = DVector::zeros(f.len());
        for (b, (_, cols)) in self.blocks.iter().enumerate() {
            let mut xl = [w[3 * b], w[3 * b + 1], w[3 * b + 2]];
            for &(jj, v) in self.p.group(b) {
                for (x, v) in xl.iter_mut().zip(v) {
                    *x -= v * xg[jj];
                }
            }
            for (&c, &v) in cols.iter().zip(&xl) {
                x[c] = v;
            }
        }
        for (&c, &v) in self.gc.iter().zip(xg.iter()) {
            x[c] = v;
        }
        x.as_slice().iter().all(|v| v.is_finite()).then_some(x)
    }

    /// The explicit inverse, from the factors (J⁻¹ above), by Gauss–Jordan where
    /// that fails its check.
    pub fn inverse(&self) -> Option<DMatrix<f64>> {
        self.explicit(&self.jac)
            .or_else(|| invert(self.jac.clone()))
    }

    /// The explicit inverse of `a` (the matrix these are the factors of) from the factors,
    /// checked on one vector (J (J⁻¹ 1) = 1 to 1e-9).
    fn explicit(&self, a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let n = a.nrows();
        let g = self.gr.len();
        let nl = 3 * self.blocks.len();
        // S⁻¹ (g × g) and Q = C A⁻¹ (g × nl), row-major
        let si = self.s.inverse()?;
        let (p, c) = (self.p.dense_by_blocks(g), self.c.dense_by_rows(nl));
        let mut q = vec![0.0; g * nl];
        for (qrow, crow) in q.chunks_exact_mut(nl).zip(c.chunks_exact(nl)) {
            for (b, inv) in self.ai.iter().enumerate() {
                let c3 = Vector3::new(crow[3 * b], crow[3 * b + 1], crow[3 * b + 2]);
                qrow[3 * b..3 * b + 3].copy_from_slice(inv.tr_mul(&c3).as_slice());
            }
        }
        // rows of −(a row of X) · Y for row-major X (rows × inner) and Y (inner × cols)
        fn mul_neg(x: &[f64], y: &[f64], inner: usize, cols: usize) -> Vec<f64> {
            let mut out = vec![0.0; x.len() / inner * cols];
            for (orow, xrow) in out.chunks_exact_mut(cols).zip(x.chunks_exact(inner)) {
                for (yrow, &f) in y.chunks_exact(cols).zip(xrow) {
                    if f != 0.0 {
                        for (o, &v) in orow.iter_mut().zip(yrow) {
                            *o -= f * v;
                        }
                    }
                }
            }
            out
        }
        // −S⁻¹Q (g × nl), −P S⁻¹ (nl × g), A⁻¹ + P S⁻¹ Q = A⁻¹ − P (−S⁻¹Q)
        let h_gl = mul_neg(&si, &q, g, nl);
        let h_lg = mul_neg(&p, &si, g, g);
        let mut h_ll = mul_neg(&p, &h_gl, g, nl);
        for (b, inv) in self.ai.iter().enumerate() {
            for i in 0..3 {
                for j in 0..3 {
                    h_ll[(3 * b + i) * nl + 3 * b + j] += inv[(i, j)];
                }
            }
        }
        // back to the matrix's order: H[unknown, residual]
        let lr: Vec<usize> = self.blocks.iter().flat_map(|(r, _)| *r).collect();
        let lc: Vec<usize> = self.blocks.iter().flat_map(|(_, c)| *c).collect();
        let mut h = DMatrix::zeros(n, n);
        let mut put = |us: &[usize], rs: &[usize], part: &[f64]| {
            for (i, &u) in us.iter().enumerate() {
                for (j, &r) in rs.iter().enumerate() {
                    h[(u, r)] = part[i * rs.len() + j];
                }
            }
        };
        put(&lc, &lr, &h_ll);
        put(&lc, &self.gr, &h_lg);
        put(&self.gc, &lr, &h_gl);
        put(&self.gc, &self.gr, &si);
        // pivoting within the blocks only: checked on one vector
        let ones = DVector::from_element(n, 1.0);
        let err = (a * (&h * &ones) - ones).amax();
        (err <= 1e-9 && h.as_slice().iter().all(|v| v.is_finite())).then_some(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The explicit inverse from the block factorization alone (no Gauss–Jordan fallback).
    fn invert_bordered(a: &DMatrix<f64>, blocks: &[Block]) -> Option<DMatrix<f64>> {
        BorderedLu::factor(a, blocks)?.explicit(a)
    }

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

    /// The small dense LU against nalgebra's on random, badly scaled and pivot-needing
    /// matrices (solve and inverse), and None for a singular one.
    #[test]
    fn small_lu_matches_nalgebra() {
        let mut u = crate::testing::uniform(11);
        for (i, n) in [1usize, 2, 5, 15, 23]
            .into_iter()
            .cycle()
            .take(40)
            .enumerate()
        {
            let scale = 10f64.powi(i as i32 % 9 - 4);
            // a zero leading entry: the first column must pivot
            let a = DMatrix::from_fn(n, n, |r, c| {
                if r == 0 && c == 0 && n > 1 {
                    0.0
                } else {
                    (u() - 0.5) * if c % 3 == 1 { scale } else { 1.0 }
                }
            });
            let b = DVector::from_fn(n, |_, _| u() - 0.5);
            let want = a.clone().lu().solve(&b).unwrap();
            let lu = SmallLu::new(a.transpose().as_slice().to_vec(), n).unwrap();
            let mut got = b.as_slice().to_vec();
            lu.solve_mut(&mut got);
            let got = DVector::from_vec(got);
            assert!(
                (&got - &want).amax() <= 1e-9 * want.amax(),
                "n {n}: {got} vs {want}"
            );
            assert!(
                (&a * &got - &b).amax() <= 1e-12 * (1.0 + scale.recip()),
                "n {n}"
            );
            let inv = DMatrix::from_row_slice(n, n, &lu.inverse().unwrap());
            assert!(
                (&a * inv - DMatrix::identity(n, n)).amax() <= 1e-10,
                "n {n}"
            );
        }
        let singular = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0];
        assert!(SmallLu::new(singular, 3).is_none());
        assert!(SmallLu::new(vec![1.0, f64::NAN, 0.0, 1.0], 2).is_none());
    }

    /// A matrix of the general model's structure: N − 1 span blocks of three rows that
    /// depend on their span's four unknowns and two neighbouring sinkages, a dense border.
    fn bordered(wheels: usize, seed: u64) -> (DMatrix<f64>, Vec<Block>) {
        let ns = wheels - 1;
        let m = 5 * wheels - 2;
        let mut u = crate::testing::uniform(seed);
        let mut a = DMatrix::zeros(m, m);
        let blocks: Vec<_> = (0..ns)
            .map(|j| {
                (
                    [3 * j, 3 * j + 1, 3 * j + 2],
                    [4 * j + 1, 4 * j + 2, 4 * j + 3],
                )
            })
            .collect();
        for j in 0..ns {
            for r in 3 * j..3 * j + 3 {
                for c in [
                    4 * j,
                    4 * j + 1,
                    4 * j + 2,
                    4 * j + 3,
                    4 * ns + j,
                    4 * ns + j + 1,
                ] {
                    a[(r, c)] = u() - 0.5
                        + if c == 4 * j + 1 + (r - 3 * j) {
                            2.0
                        } else {
                            0.0
                        };
                }
            }
        }
        for r in 3 * ns..m {
            for c in 0..m {
                a[(r, c)] = u() - 0.5 + if c == 4 * ns + (r - 3 * ns) { 3.0 } else { 0.0 };
            }
        }
        (a, blocks)
    }

    #[test]
    fn bordered_factorization_solves_like_the_inverse() {
        for (wheels, seed) in [(2usize, 1u64), (5, 3), (7, 4), (9, 5)] {
            let (a, blocks) = bordered(wheels, seed);
            let inv = invert(a.clone()).unwrap();
            let lu = BorderedLu::new(a.clone(), &blocks).unwrap();
            let mut u = crate::testing::uniform(seed + 10);
            let f = DVector::from_fn(a.nrows(), |_, _| u() - 0.5);
            let x = lu.solve(&f).unwrap();
            assert!((&x - &inv * &f).amax() <= 1e-11 * x.amax(), "N = {wheels}");
            assert!((&a * &x - &f).amax() <= 1e-11, "N = {wheels}");
            let back = lu.inverse().unwrap();
            assert!((&back - &inv).amax() <= 1e-11 * inv.amax());
        }
        let (mut a, blocks) = bordered(5, 6);
        a[(0, 5)] = 0.1;
        assert!(BorderedLu::new(a, &blocks).is_err());
    }

    /// Broyden's updates in product form on a factorization give the inverse the same
    /// updates give an explicit one, before and after the product is made explicit.
    #[test]
    fn product_form_updates_match_explicit_ones() {
        let (a, blocks) = bordered(7, 8);
        let n = a.nrows();
        let mut product = JacobianInverse::factored(BorderedLu::new(a.clone(), &blocks).unwrap());
        let mut dense = JacobianInverse::Dense(invert(a).unwrap());
        let mut u = crate::testing::uniform(21);
        let f = DVector::from_fn(n, |_, _| u() - 0.5);
        for k in 0..PRODUCT_UPDATES + 4 {
            let s = DVector::from_fn(n, |_, _| u() - 0.5);
            let df = DVector::from_fn(n, |_, _| u() - 0.5);
            product.broyden_update(&s, &df);
            dense.broyden_update(&s, &df);
            let (x, want) = (product.apply(&f).unwrap(), dense.apply(&f).unwrap());
            assert!(
                (&x - &want).amax() <= 1e-10 * want.amax(),
                "after {} updates: {:e}",
                k + 1,
                (&x - &want).amax()
            );
            // the secant condition of the last update: H Δf = s
            let h_df = product.apply(&df).unwrap();
            assert!(
                (h_df - &s).amax() <= 1e-10 * s.amax(),
                "after {} updates",
                k + 1
            );
            let explicit = matches!(product, JacobianInverse::Dense(_));
            assert_eq!(explicit, k >= PRODUCT_UPDATES, "after {} updates", k + 1);
        }
    }

    #[test]
    fn bordered_inverse_matches_gauss_jordan() {
        for (wheels, seed) in [(2usize, 1u64), (4, 2), (5, 3), (7, 4), (9, 5)] {
            let (a, blocks) = bordered(wheels, seed);
            let want = invert(a.clone()).unwrap();
            let got = invert_bordered(&a, &blocks).unwrap();
            let err = (&got - &want).abs().max();
            assert!(err <= 1e-11 * want.abs().max(), "N = {wheels}: {err:e}");
            let id = &a * &got - DMatrix::identity(a.nrows(), a.nrows());
            assert!(id.abs().max() <= 1e-11, "N = {wheels}");
        }
        // not so structured (a block's row in another block's column), a singular block:
        // refused (the caller inverts the whole)
        let (mut a, blocks) = bordered(5, 6);
        a[(0, 5)] = 0.1;
        assert!(invert_bordered(&a, &blocks).is_none());
        assert!(invert(a.clone()).is_some());
        let (mut a, blocks) = bordered(5, 7);
        for c in [1, 2, 3] {
            a[(1, c)] = 2.0 * a[(0, c)];
        }
        assert!(invert_bordered(&a, &blocks).is_none());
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
