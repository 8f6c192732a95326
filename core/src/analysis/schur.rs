//! The real Schur decomposition `A = U T U^T` and the eigenvalues of a real matrix.
//!
//! Written here because nalgebra 0.33's `Schur` does not converge on some ordinary matrices
//! (its QR iteration has no exceptional shifts: it loops forever with the default settings),
//! faer 0.24 keeps its real Schur form private, and the analysis tools must never hang. The
//! algorithm is the textbook one LAPACK's `dlahqr` implements: Householder reduction to
//! Hessenberg form (faer's blocked `hessenberg_in_place` from [`FAER_HESSENBERG_MIN`] states
//! on, nalgebra's unblocked one below, where faer's setup costs more than it saves), then the
//! Francis double-shift QR iteration with the Ahues-Tisseur deflation test and exceptional
//! shifts after 10 and 20 iterations without deflation, accumulating the transformations;
//! 2 x 2 diagonal blocks with real eigenvalues are split by a rotation, so that the 2 x 2
//! blocks of `T` hold exactly the complex-conjugate pairs.

use crate::error::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
};
use faer::{Conj, MatMut, MatRef, Par};
use nalgebra::{Complex, DMatrix};

/// From this size on the Hessenberg reduction is faer's blocked one (measured: at n = 200
/// 2.3 ms against nalgebra's 4.7 ms with `Q`; at n = 10 faer takes 10 us, nalgebra 1 us).
pub const FAER_HESSENBERG_MIN: usize = 48;

/// A real Schur decomposition `A = U T U^T`: `U` orthogonal, `T` upper quasi-triangular with
/// 1 x 1 blocks (real eigenvalues) and 2 x 2 blocks (complex pairs, `T[k+1, k] != 0`).
#[derive(Clone, Debug)]
pub struct RealSchur {
    /// The orthogonal factor `U`.
    pub u: DMatrix<f64>,
    /// The quasi-triangular factor `T`.
    pub t: DMatrix<f64>,
}

impl RealSchur {
    /// The eigenvalues, in the order of the diagonal blocks of `T` (a complex pair with the
    /// positive imaginary part first).
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let t = &self.t;
        let n = t.nrows();
        let mut out = Vec::with_capacity(n);
        let mut k = 0;
        while k < n {
            if k + 1 < n && t[(k + 1, k)] != 0.0 {
                let (a, b, c, d) = (t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
                let re = 0.5 * (a + d);
                let im = (-(b * c) - 0.25 * (a - d) * (a - d)).max(0.0).sqrt();
                out.push(Complex::new(re, im));
                out.push(Complex::new(re, -im));
                k += 2;
            } else {
                out.push(Complex::new(t[(k, k)], 0.0));
                k += 1;
            }
        }
        out
    }

    /// The start index of each diagonal block of `T`, then `n`.
    pub fn block_starts(&self) -> Vec<usize> {
        let n = self.t.nrows();
        let mut starts = Vec::with_capacity(n + 1);
        let mut i = 0;
        while i < n {
            starts.push(i);
            i += if i + 1 < n && self.t[(i + 1, i)] != 0.0 {
                2
            } else {
                1
            };
        }
        starts.push(n);
        starts
    }
}

/// Column-major `n x n` storage with unchecked-looking but bounds-checked access.
struct Sq<'a> {
    a: &'a mut [f64],
    n: usize,
}

impl Sq<'_> {
    #[inline(always)]
    fn g(&self, i: usize, j: usize) -> f64 {
        self.a[j * self.n + i]
    }
    #[inline(always)]
    fn s(&mut self, i: usize, j: usize, v: f64) {
        self.a[j * self.n + i] = v;
    }
}

/// Applies the reflector `I - t1 w w^T`, `w = [1, v2, v3][..nr]`, to rows `k..k+nr` of columns
/// `cols` of `m` (from the left).
#[inline(always)]
fn reflect_rows(
    m: &mut Sq<'_>,
    k: usize,
    nr: usize,
    v: [f64; 3],
    t1: f64,
    cols: std::ops::Range<usize>,
) {
    for j in cols {
        let mut sum = m.g(k, j) + v[1] * m.g(k + 1, j);
        if nr == 3 {
            sum += v[2] * m.g(k + 2, j);
        }
        m.s(k, j, m.g(k, j) - sum * t1);
        m.s(k + 1, j, m.g(k + 1, j) - sum * t1 * v[1]);
        if nr == 3 {
            m.s(k + 2, j, m.g(k + 2, j) - sum * t1 * v[2]);
        }
    }
}

/// Applies the reflector to columns `k..k+nr` of rows `rows` of `m` (from the right).
#[inline(always)]
fn reflect_cols(
    m: &mut Sq<'_>,
    k: usize,
    nr: usize,
    v: [f64; 3],
    t1: f64,
    rows: std::ops::Range<usize>,
) {
    let n = m.n;
    let (c0, rest) = m.a[k * n..].split_at_mut(n);
    let (c1, rest) = rest.split_at_mut(n);
    let c2 = if nr == 3 { Some(&mut rest[..n]) } else { None };
    match c2 {
        Some(c2) => {
            for j in rows {
                let sum = c0[j] + v[1] * c1[j] + v[2] * c2[j];
                c0[j] -= sum * t1;
                c1[j] -= sum * t1 * v[1];
                c2[j] -= sum * t1 * v[2];
            }
        }
        None => {
            for j in rows {
                let sum = c0[j] + v[1] * c1[j];
                c0[j] -= sum * t1;
                c1[j] -= sum * t1 * v[1];
            }
        }
    }
}

/// Applies the plane rotation `[c s; -s c]` to rows `p, p+1` (left, columns `cols`) and to
/// columns `p, p+1` (right, rows `rows`) of `h`, and to columns `p, p+1` of `z`.
fn rotate(h: &mut Sq<'_>, z: &mut Sq<'_>, p: usize, c: f64, s: f64) {
    let n = h.n;
    for j in p..n {
        let (x, y) = (h.g(p, j), h.g(p + 1, j));
        h.s(p, j, c * x + s * y);
        h.s(p + 1, j, -s * x + c * y);
    }
    for i in 0..n.min(p + 2) {
        let (x, y) = (h.g(i, p), h.g(i, p + 1));
        h.s(i, p, c * x + s * y);
        h.s(i, p + 1, -s * x + c * y);
    }
    for i in 0..n {
        let (x, y) = (z.g(i, p), z.g(i, p + 1));
        z.s(i, p, c * x + s * y);
        z.s(i, p + 1, -s * x + c * y);
    }
}

/// Splits the 2 x 2 block at `p` when its eigenvalues are real (makes `h[p+1, p] = 0`).
fn split_real_block(h: &mut Sq<'_>, z: &mut Sq<'_>, p: usize) {
    let (a, b, c, d) = (h.g(p, p), h.g(p, p + 1), h.g(p + 1, p), h.g(p + 1, p + 1));
    let half = 0.5 * (a - d);
    let disc = half * half + b * c;
    if disc < 0.0 || c == 0.0 {
        return;
    }
    // Eigenvalue lambda = d + z with z = half + sign(half) sqrt(disc) (no cancellation);
    // its eigenvector is (z, c).
    let zz = half + disc.sqrt().copysign(if half == 0.0 { 1.0 } else { half });
    let (x, y) = (zz, c);
    let norm = x.hypot(y);
    if norm == 0.0 || !norm.is_finite() {
        return;
    }
    let (cs, sn) = (x / norm, y / norm);
    rotate(h, z, p, cs, sn);
    h.s(p + 1, p, 0.0);
}

/// The Hessenberg reduction `A = Q H Q^T` of the square matrix `a` (`n >= 1`): `H` and `Q`
/// column-major (entries of `H` below the subdiagonal are not cleared).
fn hessenberg(a: &DMatrix<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = a.nrows();
    if n < FAER_HESSENBERG_MIN {
        let (q, h) = a.clone().hessenberg().unpack();
        return (h.as_slice().to_vec(), q.as_slice().to_vec());
    }
    // faer: the reflectors in the lower part of `h`, their block factors in `factors`; `Q` is
    // the identity with the reflector sequence applied on the right (as faer's own `evd`).
    let mut h = a.as_slice().to_vec();
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = 1.0;
    }
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1);
    let mut factors = vec![0.0; bs * (n - 1)];
    let par = Par::Seq;
    let mut buf = MemBuffer::new(StackReq::any_of(&[
        hessenberg_in_place_scratch::<f64>(n, bs, par, Default::default()),
        apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(n - 1, bs, n - 1),
    ]));
    let stack = MemStack::new(&mut buf);
    hessenberg_in_place(
        MatMut::from_column_major_slice_mut(&mut h, n, n),
        MatMut::from_column_major_slice_mut(&mut factors, bs, n - 1),
        par,
        stack,
        Default::default(),
    );
    apply_block_householder_sequence_on_the_right_in_place_with_conj(
        MatRef::from_column_major_slice(&h, n, n).submatrix(1, 0, n - 1, n - 1),
        MatRef::from_column_major_slice(&factors, bs, n - 1),
        Conj::No,
        MatMut::from_column_major_slice_mut(&mut q, n, n).submatrix_mut(1, 1, n - 1, n - 1),
        par,
        stack,
    );
    (h, q)
}

/// The real Schur decomposition of the square matrix `a`. Errors: a non-square or
/// non-finite matrix, or the QR iteration not converging (30 iterations per eigenvalue on
/// average; not seen in practice).
pub fn real_schur(a: &DMatrix<f64>) -> Result<RealSchur> {
    const WHO: &str = "schur";
    if !a.is_square() {
        return Err(Error::invalid(
            WHO,
            format!("matrix is {} x {}, not square", a.nrows(), a.ncols()),
        ));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(WHO, "matrix has a non-finite entry"));
    }
    let n = a.nrows();
    if n == 0 {
        return Ok(RealSchur {
            u: DMatrix::zeros(0, 0),
            t: DMatrix::zeros(0, 0),
        });
    }
    let (mut hbuf, mut zbuf) = hessenberg(a);
    let mut h = Sq { a: &mut hbuf, n };
    let mut z = Sq { a: &mut zbuf, n };
    for j in 0..n {
        for i in j + 2..n {
            h.s(i, j, 0.0);
        }
    }
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    let mut budget = itmax * n;
    // `i` is the last row of the active block (inclusive), as an isize to step below 0.
    let mut i = n as isize - 1;
    while i >= 0 {
        let iu = i as usize;
        let mut l = 0usize;
        let mut converged = false;
        for its in 0..=itmax {
            // A small subdiagonal element.
            let mut k = iu;
            while k > l {
                let hk = h.g(k, k - 1).abs();
                if hk <= smlnum {
                    break;
                }
                let mut tst = h.g(k - 1, k - 1).abs() + h.g(k, k).abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += h.g(k - 1, k - 2).abs();
                    }
                    if k + 1 < n {
                        tst += h.g(k + 1, k).abs();
                    }
                }
                if hk <= ulp * tst {
                    let ab = hk.max(h.g(k - 1, k).abs());
                    let ba = hk.min(h.g(k - 1, k).abs());
                    let diff = (h.g(k - 1, k - 1) - h.g(k, k)).abs();
                    let aa = h.g(k, k).abs().max(diff);
                    let bb = h.g(k, k).abs().min(diff);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h.s(l, l - 1, 0.0);
            }
            if l + 1 >= iu {
                converged = true;
                break;
            }
            if budget == 0 {
                break;
            }
            budget -= 1;
            // Shifts: the eigenvalues of the trailing 2 x 2 block, or exceptional ones.
            let (h11, h12, h21, h22);
            if its == 10 {
                let s = h.g(l + 1, l).abs() + h.g(l + 2, l + 1).abs();
                h11 = 0.75 * s + h.g(l, l);
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else if its == 20 {
                let s = h.g(iu, iu - 1).abs() + h.g(iu - 1, iu - 2).abs();
                h11 = 0.75 * s + h.g(iu, iu);
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h.g(iu - 1, iu - 1);
                h21 = h.g(iu, iu - 1);
                h12 = h.g(iu - 1, iu);
                h22 = h.g(iu, iu);
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                (rt1r, rt1i, rt2r, rt2i) = (0.0, 0.0, 0.0, 0.0);
            } else {
                let (a11, a12, a21, a22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = (a11 + a22) / 2.0;
                let det = (a11 - tr) * (a22 - tr) - a12 * a21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    let (r1, r2) = (tr + rtdisc, tr - rtdisc);
                    let pick = if (r1 - a22).abs() <= (r2 - a22).abs() {
                        r1
                    } else {
                        r2
                    } * s;
                    rt1r = pick;
                    rt2r = pick;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // Two consecutive small subdiagonals.
            let mut m = iu - 2;
            let mut v = [0.0; 3];
            loop {
                let mut h21s = h.g(m + 1, m);
                let s = (h.g(m, m) - rt2r).abs() + rt2i.abs() + h21s.abs();
                h21s /= s;
                v[0] = h21s * h.g(m, m + 1) + (h.g(m, m) - rt1r) * ((h.g(m, m) - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h.g(m, m) + h.g(m + 1, m + 1) - rt1r - rt2r);
                v[2] = h21s * h.g(m + 2, m + 1);
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v.iter_mut().for_each(|x| *x /= s);
                if m == l {
                    break;
                }
                let h00 = h.g(m, m - 1).abs() * (v[1].abs() + v[2].abs());
                let h11 = v[0].abs()
                    * (h.g(m - 1, m - 1).abs() + h.g(m, m).abs() + h.g(m + 1, m + 1).abs());
                if h00 <= ulp * h11 {
                    break;
                }
                m -= 1;
            }
            // The double-shift QR sweep (bulge chase).
            for k in m..iu {
                let nr = 3.min(iu - k + 1);
                if k > m {
                    for (r, vr) in v.iter_mut().enumerate().take(nr) {
                        *vr = h.g(k + r, k - 1);
                    }
                }
                // Householder reflector for v (LAPACK's dlarfg): beta, the tail, t1.
                let alpha = v[0];
                let xnorm = if nr == 3 {
                    v[1].hypot(v[2])
                } else {
                    v[1].abs()
                };
                let t1;
                if xnorm == 0.0 {
                    t1 = 0.0;
                } else {
                    let beta = -alpha.hypot(xnorm).copysign(alpha);
                    t1 = (beta - alpha) / beta;
                    let scale = 1.0 / (alpha - beta);
                    v[1] *= scale;
                    if nr == 3 {
                        v[2] *= scale;
                    }
                    v[0] = beta;
                }
                if k > m {
                    h.s(k, k - 1, v[0]);
                    h.s(k + 1, k - 1, 0.0);
                    if k + 2 <= iu {
                        h.s(k + 2, k - 1, 0.0);
                    }
                } else if m > l {
                    h.s(k, k - 1, h.g(k, k - 1) * (1.0 - t1));
                }
                if t1 == 0.0 {
                    continue;
                }
                reflect_rows(&mut h, k, nr, v, t1, k..n);
                reflect_cols(&mut h, k, nr, v, t1, 0..(k + 3).min(iu) + 1);
                reflect_cols(&mut z, k, nr, v, t1, 0..n);
            }
        }
        if !converged {
            return Err(Error::NotConverged {
                system: WHO.into(),
                what: format!("the QR iteration did not converge for eigenvalue {iu} of {n}"),
                residual: h.g(iu, iu.saturating_sub(1)).abs(),
                tolerance: ulp,
            });
        }
        if l + 1 == iu {
            split_real_block(&mut h, &mut z, l);
        }
        i = l as isize - 1;
    }
    Ok(RealSchur {
        u: DMatrix::from_vec(n, n, zbuf),
        t: DMatrix::from_vec(n, n, hbuf),
    })
}

/// The eigenvalues of the square matrix `a` (see [`real_schur`] for the errors).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>> {
    Ok(real_schur(a)?.eigenvalues())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(a: &DMatrix<f64>) -> RealSchur {
        let s = real_schur(a).unwrap();
        let n = a.nrows();
        let recon = &s.u * &s.t * s.u.transpose();
        let scale = a.norm().max(1.0);
        assert!(
            (recon - a).amax() < 1e-12 * scale * n as f64,
            "A != U T U^T"
        );
        let ortho = s.u.transpose() * &s.u - DMatrix::identity(n, n);
        assert!(ortho.amax() < 1e-13 * n as f64);
        // Quasi-triangular, no two consecutive nonzero subdiagonals, complex pairs only.
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(s.t[(i, j)], 0.0);
            }
        }
        for k in 0..n.saturating_sub(2) {
            assert!(s.t[(k + 1, k)] == 0.0 || s.t[(k + 2, k + 1)] == 0.0);
        }
        for k in 0..n.saturating_sub(1) {
            if s.t[(k + 1, k)] != 0.0 {
                assert!(s.eigenvalues()[k].im != 0.0);
            }
        }
        s
    }

    #[test]
    fn matrices_nalgebra_does_not_converge_on() {
        for n in [1, 2, 3, 7, 20, 47, 48, 50, 120, 201] {
            let a = DMatrix::from_fn(n, n, |i, j| {
                ((i * 7 + j * 13) as f64 * 0.37).sin() - if i == j { n as f64 } else { 0.0 }
            });
            let s = check(&a);
            // The trace is the sum of the eigenvalues.
            let tr: f64 = s.eigenvalues().iter().map(|c| c.re).sum();
            assert!((tr - a.trace()).abs() < 1e-10 * n as f64);
        }
    }

    #[test]
    fn known_spectra() {
        // A rotation by 0.3 scaled by 2: eigenvalues 2 e^{+-0.3 i}.
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let a = DMatrix::from_row_slice(2, 2, &[2.0 * c, -2.0 * s, 2.0 * s, 2.0 * c]);
        let e = check(&a).eigenvalues();
        assert!((e[0].re - 2.0 * c).abs() < 1e-14 && (e[0].im - 2.0 * s).abs() < 1e-14);
        // A companion matrix of (x - 1)(x - 2)(x - 3)(x^2 + 1).
        // x^5 - 6x^4 + 12x^3 - 12x^2 + 11x - 6.
        let coef = [-6.0, 11.0, -12.0, 12.0, -6.0];
        let a = DMatrix::from_fn(5, 5, |i, j| {
            if i == 4 {
                -coef[j]
            } else if j == i + 1 {
                1.0
            } else {
                0.0
            }
        });
        let mut e = check(&a).eigenvalues();
        e.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        let want = [(0.0, -1.0), (0.0, 1.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)];
        for (g, w) in e.iter().zip(want) {
            assert!(
                (g.re - w.0).abs() < 1e-9 && (g.im - w.1).abs() < 1e-9,
                "{e:?}"
            );
        }
        // Already triangular, a zero matrix, a Jordan block (defective).
        check(&DMatrix::from_row_slice(
            3,
            3,
            &[1.0, 2.0, 3.0, 0.0, 4.0, 5.0, 0.0, 0.0, 6.0],
        ));
        check(&DMatrix::zeros(4, 4));
        let j = DMatrix::from_fn(6, 6, |i, k| {
            if k == i + 1 {
                1.0
            } else if i == k {
                0.5
            } else {
                0.0
            }
        });
        check(&j);
        assert!(real_schur(&DMatrix::zeros(2, 3)).is_err());
    }
}
