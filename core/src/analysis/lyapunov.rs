//! Lyapunov equations by the Bartels-Stewart algorithm on the real Schur form, with the
//! residual checked: continuous `A^T X + X A + Q = 0` and discrete `A^T X A - X + Q = 0`
//! (Drake's `RealContinuousLyapunovEquation` and `RealDiscreteLyapunovEquation`).
//!
//! With `A = U T U^T` (the real Schur decomposition of [`real_schur`], `T` upper quasi-triangular with
//! 1 x 1 and 2 x 2 diagonal blocks), `Y = U^T X U` solves `T^T Y + Y T = -U^T Q U` (or
//! `T^T Y T - Y = -U^T Q U`) in `O(n^3)`: recursively halved at diagonal-block boundaries
//! (the halves coupled by matrix products, faer's `matmul`), and below 32 x 32 block by
//! block, each block `Y_ij` a Sylvester equation of size at most 4 once the blocks before
//! it are known. For a symmetric `Q` only one off-diagonal half of `Y` is solved (the other
//! is its transpose), and the symmetric products are formed by their lower triangles.
//!
//! ```
//! use drake_core::analysis::lyapunov::solve_continuous_lyapunov;
//! use nalgebra::DMatrix;
//!
//! // xdot = -x: A^T X + X A + 1 = 0 gives X = 1/2.
//! let x = solve_continuous_lyapunov(&DMatrix::from_element(1, 1, -1.0),
//!                                   &DMatrix::from_element(1, 1, 1.0)).unwrap();
//! assert!((x[(0, 0)] - 0.5).abs() < 1e-15);
//! ```

use super::schur::real_schur;
use crate::error::{Error, Result};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par};
use nalgebra::DMatrix;

const WHO: &str = "lyapunov";

/// Largest relative residual `|A^T X + X A + Q|_F / (2 |A|_F |X|_F + |Q|_F)` (or the discrete
/// counterpart) accepted; beyond it the equation is too ill-conditioned to trust `X`.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;

fn check(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<()> {
    if !a.is_square() {
        return Err(Error::invalid(
            WHO,
            format!("A is {} x {}, not square", a.nrows(), a.ncols()),
        ));
    }
    if q.shape() != a.shape() {
        return Err(Error::WrongSize {
            system: WHO.into(),
            what: format!("Q ({} x {})", q.nrows(), q.ncols()),
            expected: a.nrows(),
            got: q.nrows(),
        });
    }
    if a.iter().chain(q.iter()).any(|v| !v.is_finite()) {
        return Err(Error::invalid(WHO, "A or Q has a non-finite entry"));
    }
    Ok(())
}

/// Solves the small linear system `m v = r` (`k <= 4`) by Gaussian elimination with partial
/// pivoting; `false` when a pivot is negligible relative to `scale` (singular equation).
fn small_solve(m: &mut [[f64; 4]; 4], r: &mut [f64; 4], k: usize, scale: f64) -> bool {
    for c in 0..k {
        let p = (c..k)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .expect("nonempty");
        if m[p][c].abs() <= 64.0 * f64::EPSILON * scale {
            return false;
        }
        m.swap(c, p);
        r.swap(c, p);
        for i in c + 1..k {
            let f = m[i][c] / m[c][c];
            for j in c..k {
                m[i][j] -= f * m[c][j];
            }
            r[i] -= f * r[c];
        }
    }
    for c in (0..k).rev() {
        let mut s = r[c];
        for j in c + 1..k {
            s -= m[c][j] * r[j];
        }
        r[c] = s / m[c][c];
    }
    true
}

/// Blocks of at most this many rows and columns are solved element block by element block;
/// larger ones are split in two (measured flat between 16 and 48 at n = 200).
const BASE: usize = 32;

/// Bartels-Stewart on the Schur form `T` (column-major, `n x n`): solves `op(Y) = R` in place,
/// `op(Y) = T_I^T Y + Y T_J` (continuous) or `T_I^T Y T_J - Y` (discrete), where `T_I` and
/// `T_J` are the diagonal blocks of `T` on the rows and columns of `Y`.
///
/// Recursive and blocked (as Jonsson and Kagstrom's RECSY): a large equation is split at a
/// diagonal-block boundary into two half-size ones coupled by a matrix product (faer's
/// `matmul`), so that most of the `O(n^3)` work runs in matrix-matrix products. For a
/// symmetric right-hand side on one diagonal block (the Lyapunov equation proper) only one
/// off-diagonal half is solved and the other is its transpose, half of the work of a general
/// Sylvester solve.
struct Schur<'a> {
    t: &'a [f64],
    n: usize,
    /// `is_start[k]`: a diagonal block of `T` starts at `k` (`is_start[n]` is true).
    is_start: Vec<bool>,
    discrete: bool,
    /// The singularity threshold of the small solves is relative to this.
    scale: f64,
}

impl Schur<'_> {
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.t[j * self.n + i]
    }

    fn t(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(self.t, self.n, self.n)
    }

    /// The diagonal blocks `(start, size)` of `T` in `lo..hi`.
    fn blocks(&self, lo: usize, hi: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::with_capacity(hi - lo);
        let mut k = lo;
        while k < hi {
            let p = if k + 1 < hi && !self.is_start[k + 1] {
                2
            } else {
                1
            };
            out.push((k, p));
            k += p;
        }
        out
    }

    /// A block boundary in the middle of `lo..hi` (`hi - lo > 2`), relative to `lo`.
    fn split(&self, lo: usize, hi: usize) -> usize {
        let mid = lo + (hi - lo) / 2;
        if self.is_start[mid] {
            mid - lo
        } else {
            mid + 1 - lo
        }
    }

    /// `op(Y) = R` for one `p x q` block `Y` at `(i0, j0)`: a linear system of size `p q`.
    fn block_solve(
        &self,
        (i0, p): (usize, usize),
        (j0, q): (usize, usize),
        rhs: &[[f64; 2]; 2],
    ) -> Result<[[f64; 2]; 2]> {
        // vec(Y) column-major: index a + p * b for Y[a][b].
        let k = p * q;
        let mut m = [[0.0; 4]; 4];
        let mut r = [0.0; 4];
        for b in 0..q {
            for a in 0..p {
                let row = a + p * b;
                r[row] = rhs[a][b];
                for bb in 0..q {
                    for aa in 0..p {
                        let col = aa + p * bb;
                        // Coefficient of Y[aa][bb] in op(Y)[a][b].
                        let tii = self.at(i0 + aa, i0 + a); // (Tii^T)[a][aa]
                        let tjj = self.at(j0 + bb, j0 + b); // Tjj[bb][b]
                        m[row][col] = if self.discrete {
                            tii * tjj - if a == aa && b == bb { 1.0 } else { 0.0 }
                        } else {
                            (if b == bb { tii } else { 0.0 }) + if a == aa { tjj } else { 0.0 }
                        };
                    }
                }
            }
        }
        if !small_solve(&mut m, &mut r, k, self.scale) {
            return Err(Error::invalid(
                WHO,
                if self.discrete {
                    "singular discrete Lyapunov equation: A has eigenvalues with lambda_i lambda_j = 1"
                } else {
                    "singular Lyapunov equation: A has eigenvalues with lambda_i + lambda_j = 0"
                },
            ));
        }
        let mut out = [[0.0; 2]; 2];
        for (b, col) in r.chunks(p).take(q).enumerate() {
            for (a, v) in col.iter().enumerate() {
                out[a][b] = *v;
            }
        }
        Ok(out)
    }

    /// The unblocked solve of `op(Y) = R` for `Y` at rows `i_lo..` and columns `j_lo..` of
    /// `T`'s index range: block column by block column (`j`), block row by block row (`i`).
    /// With `W = Y[:, :j] T[:j, j]` (known once the columns before `j` are), the continuous
    /// block equation is `Tii^T Yij + Yij Tjj = Rij - T[:i, i]^T Y[:i, j] - W[i]`, and the
    /// discrete one `Tii^T Yij Tjj - Yij = Rij - Tii^T W[i] - T[:i, i]^T V[:i]` with
    /// `V = Y[:, j] Tjj + W` (sums over the rows and columns of `Y` only). Works on a
    /// contiguous copy of `R`.
    fn base(&self, i_lo: usize, j_lo: usize, mut r: MatMut<'_, f64>) -> Result<()> {
        let (m, cols) = (r.nrows(), r.ncols());
        let mut y = vec![0.0; m * cols];
        for j in 0..cols {
            for i in 0..m {
                y[j * m + i] = r[(i, j)];
            }
        }
        let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
        let rows = self.blocks(i_lo, i_lo + m);
        // W (m x 2) and V (m x 2), column-major.
        let mut w = vec![0.0; 2 * m];
        let mut v = vec![0.0; 2 * m];
        for (j0, q) in self.blocks(j_lo, j_lo + cols) {
            let jl = j0 - j_lo;
            w.fill(0.0);
            for b in 0..q {
                let wb = &mut w[b * m..(b + 1) * m];
                for l in 0..jl {
                    let tl = self.at(j_lo + l, j0 + b);
                    if tl != 0.0 {
                        for (wr, yr) in wb.iter_mut().zip(&y[l * m..(l + 1) * m]) {
                            *wr += yr * tl;
                        }
                    }
                }
            }
            for &(i0, p) in &rows {
                let il = i0 - i_lo;
                let mut rhs = [[0.0; 2]; 2];
                for (a, row) in rhs.iter_mut().enumerate().take(p) {
                    let ii = i0 + a;
                    let tcol = &self.t[ii * self.n + i_lo..ii * self.n + i0];
                    for (b, out) in row.iter_mut().enumerate().take(q) {
                        let yc = (jl + b) * m;
                        let mut s = y[yc + il + a];
                        if self.discrete {
                            for aa in 0..p {
                                s -= self.at(i0 + aa, ii) * w[b * m + il + aa];
                            }
                            s -= dot(tcol, &v[b * m..b * m + il]);
                        } else {
                            s -= dot(tcol, &y[yc..yc + il]);
                            s -= w[b * m + il + a];
                        }
                        *out = s;
                    }
                }
                let sol = self.block_solve((i0, p), (j0, q), &rhs)?;
                for b in 0..q {
                    for (a, row) in sol.iter().enumerate().take(p) {
                        y[(jl + b) * m + il + a] = row[b];
                    }
                }
                if self.discrete {
                    for (a, row) in sol.iter().enumerate().take(p) {
                        for b in 0..q {
                            let mut s = w[b * m + il + a];
                            for (bb, yab) in row.iter().enumerate().take(q) {
                                s += yab * self.at(j0 + bb, j0 + b);
                            }
                            v[b * m + il + a] = s;
                        }
                    }
                }
            }
        }
        for j in 0..cols {
            for i in 0..m {
                r[(i, j)] = y[j * m + i];
            }
        }
        Ok(())
    }

    /// `op(Y) = R` for a general `R` at rows `i_lo..` and columns `j_lo..`: the larger side is
    /// split. Columns `J = (J1, J2)`, `T_J = [B11 B12; 0 B22]`: `Y1` first, then
    /// `R2 -= Y1 B12` (continuous) or `T_I^T (Y1 B12)` (discrete). Rows `I = (I1, I2)`,
    /// `T_I = [A11 A12; 0 A22]`: `Y1` first, then `R2 -= A12^T Y1` or `A12^T (Y1 T_J)`.
    fn sylvester(&self, i_lo: usize, j_lo: usize, r: MatMut<'_, f64>) -> Result<()> {
        let (m, cols) = (r.nrows(), r.ncols());
        if m <= BASE && cols <= BASE {
            return self.base(i_lo, j_lo, r);
        }
        let (t, par) = (self.t(), Par::Seq);
        if cols >= m {
            let k = self.split(j_lo, j_lo + cols);
            let (mut r1, mut r2) = r.split_at_col_mut(k);
            self.sylvester(i_lo, j_lo, r1.rb_mut())?;
            let b12 = t.submatrix(j_lo, j_lo + k, k, cols - k);
            if self.discrete {
                let mut y1b12 = Mat::<f64>::zeros(m, cols - k);
                matmul(&mut y1b12, Accum::Replace, r1.rb(), b12, 1.0, par);
                let ti = t.submatrix(i_lo, i_lo, m, m);
                matmul(r2.rb_mut(), Accum::Add, ti.transpose(), &y1b12, -1.0, par);
            } else {
                matmul(r2.rb_mut(), Accum::Add, r1.rb(), b12, -1.0, par);
            }
            self.sylvester(i_lo, j_lo + k, r2)
        } else {
            let k = self.split(i_lo, i_lo + m);
            let (mut r1, mut r2) = r.split_at_row_mut(k);
            self.sylvester(i_lo, j_lo, r1.rb_mut())?;
            let a12 = t.submatrix(i_lo, i_lo + k, k, m - k);
            if self.discrete {
                let mut y1tj = Mat::<f64>::zeros(k, cols);
                let tj = t.submatrix(j_lo, j_lo, cols, cols);
                matmul(&mut y1tj, Accum::Replace, r1.rb(), tj, 1.0, par);
                matmul(r2.rb_mut(), Accum::Add, a12.transpose(), &y1tj, -1.0, par);
            } else {
                matmul(r2.rb_mut(), Accum::Add, a12.transpose(), r1.rb(), -1.0, par);
            }
            self.sylvester(i_lo + k, j_lo, r2)
        }
    }

    /// `op(Y) = R` on the diagonal block at `lo` with a symmetric `R` (so `Y` is symmetric):
    /// with `T = [T11 T12; 0 T22]`, `Y11` first, then `Y12` from the Sylvester equation with
    /// `R12 - Y11 T12` (continuous) or `R12 - T11^T Y11 T12` (discrete), then `Y22` with
    /// `R22 - S - S^T`, `S = T12^T Y12` or `T12^T Y11 T12 / 2 + T12^T Y12 T22`; `Y21 = Y12^T`.
    fn lyapunov(&self, lo: usize, mut r: MatMut<'_, f64>) -> Result<()> {
        let m = r.nrows();
        if m <= BASE {
            return self.base(lo, lo, r);
        }
        let (t, par) = (self.t(), Par::Seq);
        let k = self.split(lo, lo + m);
        let (mut r11, mut r12, mut r21, mut r22) = r.rb_mut().split_at_mut(k, k);
        self.lyapunov(lo, r11.rb_mut())?;
        let t11 = t.submatrix(lo, lo, k, k);
        let t12 = t.submatrix(lo, lo + k, k, m - k);
        let t22 = t.submatrix(lo + k, lo + k, m - k, m - k);
        let mut s = Mat::<f64>::zeros(m - k, m - k);
        if self.discrete {
            let mut y11t12 = Mat::<f64>::zeros(k, m - k);
            matmul(&mut y11t12, Accum::Replace, r11.rb(), t12, 1.0, par);
            matmul(
                r12.rb_mut(),
                Accum::Add,
                t11.transpose(),
                &y11t12,
                -1.0,
                par,
            );
            self.sylvester(lo, lo + k, r12.rb_mut())?;
            let mut y12t22 = Mat::<f64>::zeros(k, m - k);
            matmul(&mut y12t22, Accum::Replace, r12.rb(), t22, 1.0, par);
            matmul(&mut s, Accum::Replace, t12.transpose(), &y11t12, 0.5, par);
            matmul(&mut s, Accum::Add, t12.transpose(), &y12t22, 1.0, par);
        } else {
            matmul(r12.rb_mut(), Accum::Add, r11.rb(), t12, -1.0, par);
            self.sylvester(lo, lo + k, r12.rb_mut())?;
            matmul(&mut s, Accum::Replace, t12.transpose(), r12.rb(), 1.0, par);
        }
        for j in 0..m - k {
            for i in 0..m - k {
                r22[(i, j)] -= s[(i, j)] + s[(j, i)];
            }
        }
        self.lyapunov(lo + k, r22.rb_mut())?;
        for j in 0..k {
            for i in 0..m - k {
                r21[(i, j)] = r12[(j, i)];
            }
        }
        Ok(())
    }
}

fn is_symmetric(q: &DMatrix<f64>) -> bool {
    let n = q.nrows();
    (0..n).all(|i| (0..i).all(|j| q[(i, j)] == q[(j, i)]))
}

fn view(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

fn view_mut(m: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = m.shape();
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

/// `dst = alpha lhs rhs` (faer's `matmul`, single-threaded); with `lower`, only the lower
/// triangle of `dst` is computed and mirrored into the upper one (for symmetric products).
fn product(
    dst: &mut DMatrix<f64>,
    lhs: MatRef<'_, f64>,
    rhs: MatRef<'_, f64>,
    alpha: f64,
    lower: bool,
) {
    if lower {
        triangular::matmul(
            view_mut(dst),
            BlockStructure::TriangularLower,
            Accum::Replace,
            lhs,
            BlockStructure::Rectangular,
            rhs,
            BlockStructure::Rectangular,
            alpha,
            Par::Seq,
        );
        let n = dst.nrows();
        for j in 0..n {
            for i in 0..j {
                dst[(i, j)] = dst[(j, i)];
            }
        }
    } else {
        matmul(view_mut(dst), Accum::Replace, lhs, rhs, alpha, Par::Seq);
    }
}

fn solve(a: &DMatrix<f64>, q: &DMatrix<f64>, discrete: bool) -> Result<DMatrix<f64>> {
    check(a, q)?;
    let n = a.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let schur = real_schur(a)?;
    let mut is_start = vec![false; n + 1];
    for k in schur.block_starts() {
        is_start[k] = true;
    }
    let (u, t) = (schur.u, schur.t);
    let sym = is_symmetric(q);
    // Y = -U^T Q U, then solved in place; X = U Y U^T (exactly symmetric for a symmetric Q).
    let mut tmp = DMatrix::zeros(n, n);
    let mut y = DMatrix::zeros(n, n);
    product(&mut tmp, view(q), view(&u), 1.0, false);
    product(&mut y, view(&u).transpose(), view(&tmp), -1.0, sym);
    let scale = t.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let schur = Schur {
        t: t.as_slice(),
        n,
        is_start,
        discrete,
        scale: if discrete { scale * scale } else { scale },
    };
    if sym {
        schur.lyapunov(0, view_mut(&mut y))?;
    } else {
        schur.sylvester(0, 0, view_mut(&mut y))?;
    }
    product(&mut tmp, view(&u), view(&y), 1.0, false);
    let mut x = DMatrix::zeros(n, n);
    product(&mut x, view(&tmp), view(&u).transpose(), 1.0, sym);
    // The residual A^T X + X A + Q (for a symmetric X: M + M^T + Q with M = X A) or
    // A^T X A - X + Q.
    product(&mut tmp, view(&x), view(a), 1.0, false);
    let mut res = DMatrix::zeros(n, n);
    if discrete {
        product(&mut res, view(a).transpose(), view(&tmp), 1.0, sym);
        res -= &x;
    } else if sym {
        res.copy_from(&tmp);
        res += tmp.transpose();
    } else {
        res.copy_from(&tmp);
        matmul(
            view_mut(&mut res),
            Accum::Add,
            view(a).transpose(),
            view(&x),
            1.0,
            Par::Seq,
        );
    }
    res += q;
    let an = a.norm();
    let denom = if discrete { an * an } else { 2.0 * an } * x.norm() + q.norm() + x.norm();
    let rel = res.norm() / denom.max(f64::MIN_POSITIVE);
    if rel.is_nan() || rel > RESIDUAL_TOLERANCE {
        return Err(Error::NotConverged {
            system: WHO.into(),
            what: "the Lyapunov equation is too ill-conditioned (relative residual of X)".into(),
            residual: rel,
            tolerance: RESIDUAL_TOLERANCE,
        });
    }
    Ok(x)
}

/// Solves `A^T X + X A + Q = 0` (`A`, `Q` square of one size). For a Hurwitz `A` and
/// symmetric positive definite `Q` the solution is symmetric positive definite, and
/// `V(x) = x^T X x` is a Lyapunov function of `xdot = A x`. The result is symmetrized when
/// `Q` is symmetric.
///
/// Errors: [`Error::InvalidArgument`] for a non-square `A`, non-finite entries, or a
/// singular equation (eigenvalues `lambda_i + lambda_j = 0`); [`Error::WrongSize`] when `Q`
/// does not match; [`Error::NotConverged`] when the relative residual of the solution
/// exceeds [`RESIDUAL_TOLERANCE`].
pub fn solve_continuous_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    solve(a, q, false)
}

/// Solves `A^T X A - X + Q = 0`. For a Schur-stable `A` (spectral radius < 1) and symmetric
/// positive definite `Q` the solution is symmetric positive definite, and `V(x) = x^T X x`
/// is a Lyapunov function of `x[n+1] = A x[n]`.
///
/// Errors: as [`solve_continuous_lyapunov`], singular when `lambda_i lambda_j = 1`.
pub fn solve_discrete_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    solve(a, q, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic test matrix with complex and real eigenvalues, shifted to be stable.
    fn test_matrix(n: usize, shift: f64) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| {
            ((i * 7 + j * 13) as f64 * 0.37).sin() + if i == j { shift } else { 0.0 }
        })
    }

    #[test]
    fn continuous_and_discrete_residuals_are_small() {
        for n in [1, 2, 3, 7, 20] {
            let a = test_matrix(n, -(n as f64));
            let q = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.1 });
            let x = solve_continuous_lyapunov(&a, &q).unwrap();
            let r = a.transpose() * &x + &x * &a + &q;
            assert!(
                r.amax() < 1e-11 * x.amax().max(1.0),
                "n = {n}: {}",
                r.amax()
            );
            // Positive definite for a Hurwitz A.
            assert!(x.clone().symmetric_eigenvalues().min() > 0.0);
            let ad = &a / (2.0 * n as f64 + 1.0);
            let xd = solve_discrete_lyapunov(&ad, &q).unwrap();
            let r = ad.transpose() * &xd * &ad - &xd + &q;
            assert!(
                r.amax() < 1e-12 * xd.amax().max(1.0),
                "n = {n}: {}",
                r.amax()
            );
        }
    }

    #[test]
    fn non_symmetric_right_hand_sides() {
        let a = test_matrix(5, -4.0);
        let q = DMatrix::from_fn(5, 5, |i, j| (i as f64) - 2.0 * j as f64);
        let x = solve_continuous_lyapunov(&a, &q).unwrap();
        assert!((a.transpose() * &x + &x * &a + &q).amax() < 1e-11);
        let ad = &a * 0.1;
        let x = solve_discrete_lyapunov(&ad, &q).unwrap();
        assert!((ad.transpose() * &x * &ad - &x + &q).amax() < 1e-12);
    }

    /// Sizes above the unblocked solve's `BASE` (split recursively, 2 x 2 blocks falling on
    /// the split points in some of them), symmetric and non-symmetric right-hand sides: the
    /// residuals, computed here with nalgebra's products, and the symmetry of `X`.
    #[test]
    fn recursive_sizes_residuals_are_small() {
        for n in [33, 47, 64, 97, 150] {
            let a = test_matrix(n, -(n as f64) * 0.8);
            let ad = &a / (2.0 * a.norm());
            let qs = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    1.0 + (i % 3) as f64
                } else {
                    0.2 / (1.0 + (i as f64 - j as f64).abs())
                }
            });
            let qn = DMatrix::from_fn(n, n, |i, j| ((3 * i + j) as f64 * 0.21).cos());
            for q in [&qs, &qn] {
                let x = solve_continuous_lyapunov(&a, q).unwrap();
                let r = a.transpose() * &x + &x * &a + q;
                assert!(
                    r.amax() < 1e-12 * x.amax() * n as f64,
                    "n = {n}: {}",
                    r.amax()
                );
                let xd = solve_discrete_lyapunov(&ad, q).unwrap();
                let r = ad.transpose() * &xd * &ad - &xd + q;
                assert!(
                    r.amax() < 1e-12 * xd.amax() * n as f64,
                    "n = {n}: {}",
                    r.amax()
                );
            }
            let x = solve_continuous_lyapunov(&a, &qs).unwrap();
            assert_eq!(x, x.transpose());
            assert!(x.symmetric_eigenvalues().min() > 0.0);
        }
    }

    /// A singular equation is found inside the recursion too: `A` of 80 states with a block
    /// of eigenvalues `+-i` in the middle (`lambda_1 + lambda_2 = 0`, and `|lambda| = 1`).
    #[test]
    fn singular_in_a_large_equation() {
        let n = 80;
        let mut a = test_matrix(n, -(n as f64));
        for j in 0..n {
            for i in j + 1..n {
                a[(i, j)] = 0.0;
            }
        }
        for k in [40, 41] {
            for j in 0..n {
                a[(k, j)] = 0.0;
            }
        }
        a[(40, 41)] = 1.0;
        a[(41, 40)] = -1.0;
        let q = DMatrix::identity(n, n);
        let err = solve_continuous_lyapunov(&a, &q).unwrap_err().to_string();
        assert!(err.contains("lambda_i + lambda_j = 0"), "{err}");
        let mut ad = &a / (2.0 * n as f64);
        ad[(40, 41)] = 1.0;
        ad[(41, 40)] = -1.0;
        let err = solve_discrete_lyapunov(&ad, &q).unwrap_err().to_string();
        assert!(err.contains("lambda_i lambda_j = 1"), "{err}");
    }

    #[test]
    fn singular_and_bad_input() {
        // A = [[0, 1], [-1, 0]]: eigenvalues +-i, lambda_1 + lambda_2 = 0.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let q = DMatrix::identity(2, 2);
        assert!(solve_continuous_lyapunov(&a, &q).is_err());
        // A rotation: |lambda| = 1.
        assert!(solve_discrete_lyapunov(&a, &q).is_err());
        assert!(solve_continuous_lyapunov(&DMatrix::zeros(2, 3), &q).is_err());
        assert!(matches!(
            solve_continuous_lyapunov(&DMatrix::identity(3, 3), &q),
            Err(Error::WrongSize { .. })
        ));
        let mut nan = q.clone();
        nan[(0, 1)] = f64::NAN;
        assert!(solve_continuous_lyapunov(&(-&q), &nan).is_err());
        assert_eq!(
            solve_continuous_lyapunov(&DMatrix::zeros(0, 0), &DMatrix::zeros(0, 0))
                .unwrap()
                .nrows(),
            0
        );
    }
}
