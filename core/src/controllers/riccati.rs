//! Algebraic Riccati equations, continuous and discrete, by the structure-preserving doubling
//! algorithm (SDA).
//!
//! The continuous equation (CARE) for `(A, B, Q, R, N)`,
//!
//! ```text
//! Aᵀ X + X A - (X B + N) R⁻¹ (Bᵀ X + Nᵀ) + Q = 0,
//! ```
//!
//! and the discrete one (DARE),
//!
//! ```text
//! X = Aᵀ X A - (Aᵀ X B + N) (R + Bᵀ X B)⁻¹ (Bᵀ X A + Nᵀ) + Q,
//! ```
//!
//! are solved for their **stabilizing** solution `X = Xᵀ >= 0`: the one for which the
//! closed loop `A - B K`, `K = R⁻¹ (Bᵀ X + Nᵀ)` (continuous) or
//! `K = (R + Bᵀ X B)⁻¹ (Bᵀ X A + Nᵀ)` (discrete), is stable.
//!
//! # Method
//! The cross term is removed first (`A ← A - B R⁻¹ Nᵀ`, `Q ← Q - N R⁻¹ Nᵀ`), leaving
//! `G = B R⁻¹ Bᵀ`. The DARE is then in the form `X = Aᵀ X (I + G X)⁻¹ A + Q` on which the
//! doubling iteration of Chu, Fan, Lin and Wang (2004) runs:
//!
//! ```text
//! A_{k+1} = A_k (I + G_k H_k)⁻¹ A_k
//! G_{k+1} = G_k + A_k (I + G_k H_k)⁻¹ G_k A_kᵀ
//! H_{k+1} = H_k + A_kᵀ H_k (I + G_k H_k)⁻¹ A_k
//! ```
//!
//! from `(A_0, G_0, H_0) = (A, G, Q)`; `H_k → X` and `A_k = Φ^(2^k) → 0` where `Φ` is the closed
//! loop, so the error falls quadratically (`ρ(Φ)^(2^k)`). The CARE is first mapped to the same
//! form by the Cayley transform `(H - γ I)⁻¹ (H + γ I)` of its Hamiltonian (Chu, Fan and Lin,
//! "A structure-preserving doubling algorithm for continuous-time algebraic Riccati
//! equations", Linear Algebra Appl. 396, 2005): with `A_γ = A - γ I` and
//! `K_γ = A_γᵀ + Q A_γ⁻¹ G`,
//!
//! ```text
//! A_0 = I + 2γ K_γ⁻ᵀ,   G_0 = 2γ A_γ⁻¹ G K_γ⁻¹,   H_0 = 2γ K_γ⁻¹ Q A_γ⁻¹,
//! ```
//!
//! which maps closed-loop eigenvalues `λ` (Re λ < 0) to `(λ + γ) / (λ - γ)` inside the unit
//! disc. Each step costs one LU factorization and a few products of `n x n` matrices, so the
//! method works on `n`, not on the `2n` Hamiltonian or symplectic pencil a Schur method
//! needs, and keeps `G_k`, `H_k` symmetric positive semi-definite throughout.
//!
//! # Checks
//! Inputs: shapes, finiteness, symmetry of `Q` and `R`, `R > 0` (Cholesky), and
//! `[Q N; Nᵀ R] >= 0`. Result: the iteration must converge with `A_k → 0` (the certificate
//! that the closed loop is stable); up to two Newton steps (Kleinman / Hewer, their Lyapunov
//! and Stein equations solved by the same doubling with `G = 0`) then polish the solution, and
//! the residual of the original equation relative to the size of its terms is returned.
//! `(A, B)` must be stabilizable and `(Q, A)` detectable (Drake's and the doubling theory's
//! assumptions): a mode of `A` on or beyond the stability boundary that is uncontrollable
//! (`rank [A - λI, B] < n`, PBH test on the eigenvalues of `A`, run to explain a failure) or
//! unobservable through `Q` (`rank [A - λI; Q] < n`, tested on every solve, cheaply: see
//! `unobservable_mode`) is an error naming the eigenvalue.

use nalgebra::{Complex, DMatrix};

use crate::analysis::lyapunov::{solve_continuous_lyapunov, solve_discrete_lyapunov};
use crate::error::{Error, Result};

/// Options of the Riccati solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiOptions {
    /// Relative change of the iterate below which the doubling iteration stops.
    pub tolerance: f64,
    /// Doubling steps allowed (each squares the closed loop; 60 reach `ρ^(2^60)`).
    pub max_iterations: usize,
    /// Largest relative residual accepted (see [`RiccatiSolution::residual`]).
    pub max_residual: f64,
    /// Check that `(Q, A)` is detectable (PBH test on the unstable eigenvalues of `A`) even
    /// when a stabilizing solution exists.
    pub check_detectability: bool,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        RiccatiOptions {
            tolerance: 1e-14,
            max_iterations: 60,
            max_residual: 1e-8,
            check_detectability: true,
        }
    }
}

/// The stabilizing solution of an algebraic Riccati equation.
#[derive(Clone, Debug, PartialEq)]
pub struct RiccatiSolution {
    /// The solution `X = Xᵀ >= 0` (`n x n`).
    pub x: DMatrix<f64>,
    /// The residual of the equation in the Frobenius norm, relative to the sum of the norms
    /// of its terms (`Aᵀ X`, `X A`, the quadratic term, `Q`): about the unit roundoff times
    /// the condition of the problem for a well-posed one.
    pub residual: f64,
    /// Doubling steps taken.
    pub iterations: usize,
    /// Eigenvalues of the closed loop `A - B K` of the optimal gain (see
    /// [`lqr`](super::lqr())), sorted by real part then imaginary part: all strictly stable.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
}

/// Which Riccati equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Continuous,
    Discrete,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Continuous => "care",
            Kind::Discrete => "dare",
        }
    }
    /// Whether an eigenvalue is on or beyond the stability boundary (within `tol`).
    fn unstable(self, l: Complex<f64>, tol: f64) -> bool {
        match self {
            Kind::Continuous => l.re >= -tol * l.norm().max(1.0),
            Kind::Discrete => l.norm() >= 1.0 - tol,
        }
    }
    /// Whether an eigenvalue is on the stability boundary (within `tol`).
    fn on_boundary(self, l: Complex<f64>, tol: f64) -> bool {
        match self {
            Kind::Continuous => l.re.abs() <= tol * l.norm().max(1.0),
            Kind::Discrete => (l.norm() - 1.0).abs() <= tol,
        }
    }
}

/// The stabilizing solution of the continuous algebraic Riccati equation (see the
/// [module docs](self)) with default options. `n` is the optional cross term (`n x m`).
///
/// Errors ([`Error::InvalidArgument`], system `"care"`): inconsistent shapes, non-finite
/// entries, `Q` or `R` not symmetric, `R` not positive definite, `[Q N; Nᵀ R]` not positive
/// semi-definite. ([`Error::Unsupported`], system `"care"`): `(A, B)` not stabilizable or
/// `(Q, A)` not detectable (the message names the eigenvalue of `A`), or no stabilizing
/// solution (the Hamiltonian has eigenvalues on the imaginary axis) or a residual above
/// [`RiccatiOptions::max_residual`].
///
/// ```
/// use drake_core::controllers::riccati::care;
/// use nalgebra::DMatrix;
/// // Double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
/// let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
/// let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
/// let s = care(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1), None).unwrap();
/// assert!((s.x[(0, 0)] - 3f64.sqrt()).abs() < 1e-12 && (s.x[(0, 1)] - 1.0).abs() < 1e-12);
/// ```
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
) -> Result<RiccatiSolution> {
    care_with(a, b, q, r, n, &RiccatiOptions::default())
}

/// [`care`] with options.
pub fn care_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    solve(Kind::Continuous, a, b, q, r, n, opts)
}

/// The stabilizing solution of the discrete algebraic Riccati equation (see the
/// [module docs](self)) with default options. Errors as [`care`] (system `"dare"`; the
/// stability boundary is the unit circle).
///
/// ```
/// use drake_core::controllers::riccati::dare;
/// use nalgebra::DMatrix;
/// // Scalar x+ = 2x + u, Q = R = 1: X = 2 + √5 (the root of X² - 4X - 1 = 0 above 1).
/// let one = DMatrix::from_element(1, 1, 1.0);
/// let s = dare(&DMatrix::from_element(1, 1, 2.0), &one, &one, &one, None).unwrap();
/// assert!((s.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-12);
/// ```
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
) -> Result<RiccatiSolution> {
    dare_with(a, b, q, r, n, &RiccatiOptions::default())
}

/// [`dare`] with options.
pub fn dare_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    solve(Kind::Discrete, a, b, q, r, n, opts)
}

fn invalid(kind: Kind, message: impl Into<String>) -> Error {
    Error::invalid(kind.name(), message)
}

fn unsupported(kind: Kind, message: impl Into<String>) -> Error {
    Error::Unsupported {
        system: kind.name().into(),
        message: message.into(),
    }
}

/// Checks that `m` is `rows x cols` with finite entries.
pub(crate) fn check_shape(
    who: &str,
    what: &str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<()> {
    if m.shape() != (rows, cols) {
        return Err(Error::invalid(
            who,
            format!(
                "{what} is {}x{}, expected {rows}x{cols}",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            who,
            format!(
                "{what}[{}, {}] = {} is not finite",
                i % rows,
                i / rows,
                m[i]
            ),
        ));
    }
    Ok(())
}

/// Checks that the square matrix `m` is symmetric to a relative `1e-10`.
pub(crate) fn check_symmetric(who: &str, what: &str, m: &DMatrix<f64>) -> Result<()> {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let asym = (m - m.transpose()).amax();
    if asym > 1e-10 * scale {
        return Err(Error::invalid(
            who,
            format!("{what} is not symmetric (max |{what} - {what}ᵀ| = {asym:e})"),
        ));
    }
    Ok(())
}

/// `(m + mᵀ) / 2`.
pub(crate) fn symmetrize(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Checks that the symmetric `m` is positive semi-definite (smallest eigenvalue at least
/// `-1e-10` times the largest magnitude) and returns an orthonormal basis of its numerical
/// kernel (eigenvalues at most `1e-10` times the largest).
pub(crate) fn psd_kernel(who: &str, what: &str, m: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = m.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let eig = m.clone().symmetric_eigen();
    let scale = eig.eigenvalues.amax().max(f64::MIN_POSITIVE);
    let min = eig.eigenvalues.min();
    if min < -1e-10 * scale {
        return Err(Error::invalid(
            who,
            format!("{what} is not positive semi-definite (smallest eigenvalue {min:e})"),
        ));
    }
    let cols: Vec<usize> = (0..n)
        .filter(|&i| eig.eigenvalues[i] <= 1e-10 * scale)
        .collect();
    Ok(DMatrix::from_fn(n, cols.len(), |i, j| {
        eig.eigenvectors[(i, cols[j])]
    }))
}

/// The validated, cross-term-free problem: `(A, G = B R⁻¹ Bᵀ, Q)` and `R⁻¹` factors.
struct Prepared {
    a: DMatrix<f64>,
    g: DMatrix<f64>,
    q: DMatrix<f64>,
    /// Orthonormal basis of the numerical kernel of `q` (`n x k`).
    q_kernel: DMatrix<f64>,
}

fn prepare(
    kind: Kind,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
) -> Result<Prepared> {
    let who = kind.name();
    let nx = a.nrows();
    let m = b.ncols();
    check_shape(who, "A", a, nx, nx)?;
    check_shape(who, "B", b, nx, m)?;
    check_shape(who, "Q", q, nx, nx)?;
    check_shape(who, "R", r, m, m)?;
    if let Some(n) = n {
        check_shape(who, "N", n, nx, m)?;
    }
    check_symmetric(who, "Q", q)?;
    check_symmetric(who, "R", r)?;
    let mut rs = r.clone();
    symmetrize(&mut rs);
    let chol = rs.clone().cholesky().ok_or_else(|| {
        invalid(
            kind,
            "R is not positive definite (its Cholesky factorization failed)",
        )
    })?;
    let mut qs = q.clone();
    symmetrize(&mut qs);
    // [Q N; Nᵀ R] >= 0 iff Q - N R⁻¹ Nᵀ >= 0 (R > 0).
    let (a_t, q_t) = match n {
        Some(n) => {
            let rinv_nt = chol.solve(&n.transpose());
            (a - b * &rinv_nt, &qs - n * &rinv_nt)
        }
        None => (a.clone(), qs),
    };
    let mut q_t = q_t;
    symmetrize(&mut q_t);
    let q_kernel = psd_kernel(who, "Q - N R⁻¹ Nᵀ", &q_t)?;
    let mut g = b * chol.solve(&b.transpose());
    symmetrize(&mut g);
    Ok(Prepared {
        a: a_t,
        g,
        q: q_t,
        q_kernel,
    })
}

fn solve(
    kind: Kind,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: Option<&DMatrix<f64>>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let p = prepare(kind, a, b, q, r, n)?;
    let nx = p.a.nrows();
    if nx == 0 {
        return Ok(RiccatiSolution {
            x: DMatrix::zeros(0, 0),
            residual: 0.0,
            iterations: 0,
            closed_loop_eigenvalues: Vec::new(),
        });
    }
    let start = match kind {
        Kind::Discrete => Some((p.a.clone(), p.g.clone(), p.q.clone())),
        Kind::Continuous => cayley(&p),
    };
    let outcome = start.and_then(|(e, g, h)| doubling(e, g, h, opts));
    let (x, iterations) = match outcome {
        Some(v) => v,
        None => return Err(diagnose(kind, &p, b, None)),
    };
    let Some((mut res, mut residual)) = residual(kind, &p, &x) else {
        return Err(diagnose(kind, &p, b, None));
    };
    // Newton refinement: the doubling iteration's own rounding (notably the Cayley transform
    // of the CARE) can leave a residual a few hundred ulps above what the data allow.
    let mut x = x;
    for _ in 0..2 {
        if residual <= 1e-14 {
            break;
        }
        let Some(x2) = newton_step(kind, &p, &x, &res, opts) else {
            break;
        };
        match self::residual(kind, &p, &x2) {
            Some((r2, rel2)) if rel2 < residual => {
                x = x2;
                res = r2;
                residual = rel2;
            }
            _ => break,
        }
    }
    if residual.is_nan() || residual > opts.max_residual {
        return Err(diagnose(kind, &p, b, Some(residual)));
    }
    if opts.check_detectability {
        if let Some(mode) = unobservable_mode(kind, &p) {
            return Err(undetectable_error(kind, mode));
        }
    }
    // The certificate: the closed loop of X is strictly stable (a diverging iterate can
    // otherwise look converged once it dwarfs the data).
    let Some(closed_loop) = closed_loop(kind, &p, &x) else {
        return Err(diagnose(kind, &p, b, None));
    };
    let closed_loop_eigenvalues = sorted_eigenvalues(&closed_loop);
    if closed_loop_eigenvalues
        .iter()
        .any(|&l| kind.unstable(l, 0.0))
    {
        return Err(diagnose(kind, &p, b, None));
    }
    Ok(RiccatiSolution {
        x,
        residual,
        iterations,
        closed_loop_eigenvalues,
    })
}

/// The CARE's Cayley-transformed start `(A_0, G_0, H_0)`; `None` when `A - γ I` or `K_γ` is
/// singular for every `γ` tried.
fn cayley(p: &Prepared) -> Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let nx = p.a.nrows();
    // γ near the geometric middle of the Hamiltonian's spectrum: eigenvalues much larger or
    // much smaller than γ map close to the unit circle and slow the doubling down (only
    // logarithmically: each step squares the contraction).
    let scale = (p.a.norm() + (p.g.norm() * p.q.norm()).sqrt()) / (nx as f64).sqrt();
    let base = if scale > 0.0 { scale } else { 1.0 };
    for factor in [1.0, 1.6, 0.6, 2.5] {
        let gamma = base * factor;
        let ag = &p.a - DMatrix::identity(nx, nx) * gamma;
        let Some(ag_lu) = usable_lu(&ag) else {
            continue;
        };
        let ag_inv_g = ag_lu.solve(&p.g)?;
        let k = ag.transpose() + &p.q * &ag_inv_g;
        let Some(k_lu) = usable_lu(&k) else {
            continue;
        };
        let kt_lu = k.transpose().lu();
        let two_g = 2.0 * gamma;
        let mut e0 = kt_lu.solve(&DMatrix::identity(nx, nx))? * two_g;
        for i in 0..nx {
            e0[(i, i)] += 1.0;
        }
        // G_0 = 2γ A_γ⁻¹ G K_γ⁻¹ = 2γ (K_γ⁻ᵀ (A_γ⁻¹ G)ᵀ)ᵀ.
        let mut g0 = kt_lu.solve(&ag_inv_g.transpose())?.transpose() * two_g;
        // H_0 = 2γ K_γ⁻¹ Q A_γ⁻¹ = 2γ K_γ⁻¹ (A_γ⁻ᵀ Q)ᵀ (Q symmetric).
        let ag_t_inv_q = ag.transpose().lu().solve(&p.q)?;
        let mut h0 = k_lu.solve(&ag_t_inv_q.transpose())? * two_g;
        symmetrize(&mut g0);
        symmetrize(&mut h0);
        if e0
            .iter()
            .chain(g0.iter())
            .chain(h0.iter())
            .all(|v| v.is_finite())
        {
            return Some((e0, g0, h0));
        }
    }
    None
}

/// LU of `m` when it is not numerically singular (reciprocal condition estimate from the
/// pivots above `n eps`).
fn usable_lu(m: &DMatrix<f64>) -> Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    let lu = m.clone().lu();
    let u = lu.u();
    let diag = u.diagonal();
    let max = diag.amax();
    let min = diag.iter().fold(f64::INFINITY, |acc, v| acc.min(v.abs()));
    if max.is_nan() || max <= 0.0 || min <= (m.nrows() as f64) * f64::EPSILON * max {
        return None;
    }
    Some(lu)
}

/// The doubling iteration from `(E_0, G_0, H_0)`: returns `(X, steps)`, or `None` when it
/// breaks down (singular `I + G H`, non-finite values) or does not converge with `E_k → 0`.
fn doubling(
    mut e: DMatrix<f64>,
    mut g: DMatrix<f64>,
    mut h: DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Option<(DMatrix<f64>, usize)> {
    let nx = e.nrows();
    let mut w = DMatrix::zeros(nx, nx);
    let mut rhs = DMatrix::zeros(nx, 2 * nx);
    for k in 1..=opts.max_iterations {
        // W = I + G H.
        g.mul_to(&h, &mut w);
        for i in 0..nx {
            w[(i, i)] += 1.0;
        }
        let lu = w.clone().lu();
        rhs.view_mut((0, 0), (nx, nx)).copy_from(&e);
        rhs.view_mut((0, nx), (nx, nx)).copy_from(&g);
        if !lu.solve_mut(&mut rhs) {
            return None;
        }
        let v1 = rhs.view((0, 0), (nx, nx)); // W⁻¹ E
        let v2 = rhs.view((0, nx), (nx, nx)); // W⁻¹ G
        let et = e.transpose();
        let mut g_next = &g + &e * v2 * &et;
        let mut h_next = &h + &et * &h * v1;
        let e_next = &e * v1;
        symmetrize(&mut g_next);
        symmetrize(&mut h_next);
        if !h_next.iter().all(|v| v.is_finite()) || !e_next.iter().all(|v| v.is_finite()) {
            return None;
        }
        let change = (&h_next - &h).norm();
        let size = h_next.norm();
        h = h_next;
        g = g_next;
        e = e_next;
        if change <= opts.tolerance * size.max(f64::MIN_POSITIVE) {
            // A_k = Φ^(2^k) must have vanished: otherwise the closed loop is not stable (the
            // iterate stalled on a mode at the stability boundary).
            if e.norm() <= opts.tolerance.sqrt() * (nx as f64) {
                return Some((h, k));
            }
            return None;
        }
        // A growing iterate with a closed loop that does not contract: divergence.
        if !g.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    None
}

/// The residual matrix of the equation (in the cross-term-free form) at `x`, and its norm
/// relative to the sum of the norms of the equation's terms; `None` when `I + G X` is
/// singular (discrete).
fn residual(kind: Kind, p: &Prepared, x: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let nx = p.a.nrows();
    let (mut res, size) = match kind {
        Kind::Continuous => {
            let xa = x * &p.a;
            let xgx = x * &p.g * x;
            let res = &xa + xa.transpose() - &xgx + &p.q;
            (res, 2.0 * xa.norm() + xgx.norm() + p.q.norm())
        }
        Kind::Discrete => {
            // X = Aᵀ X (I + G X)⁻¹ A + Q.
            let w = DMatrix::identity(nx, nx) + &p.g * x;
            let t = w.lu().solve(&p.a)?;
            let quad = p.a.transpose() * x * t;
            let res = &quad + &p.q - x;
            (res, x.norm() + quad.norm() + p.q.norm())
        }
    };
    symmetrize(&mut res);
    let rel = res.norm() / size.max(f64::MIN_POSITIVE);
    Some((res, if rel.is_finite() { rel } else { f64::INFINITY }))
}

/// The closed loop of the optimal gain for `x`: `A - G X` (continuous) or `(I + G X)⁻¹ A`
/// (discrete, equal to `A - B (R + Bᵀ X B)⁻¹ Bᵀ X A`), in the cross-term-free form (equal to
/// `A - B K` of the original problem).
fn closed_loop(kind: Kind, p: &Prepared, x: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let nx = p.a.nrows();
    match kind {
        Kind::Continuous => Some(&p.a - &p.g * x),
        Kind::Discrete => (DMatrix::identity(nx, nx) + &p.g * x).lu().solve(&p.a),
    }
}

/// Eigenvalues sorted by real part, then imaginary part.
pub(crate) fn sorted_eigenvalues(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    // Our real Schur form (faer's blocked Hessenberg reduction from 48 states), nalgebra's
    // if it refuses.
    let mut ev: Vec<Complex<f64>> = crate::analysis::schur::eigenvalues(m)
        .unwrap_or_else(|_| m.complex_eigenvalues().iter().copied().collect());
    ev.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    ev
}

/// One Newton step (Kleinman for the CARE, Hewer for the DARE) from `x` with residual `res`:
/// the correction `Δ` solves the Lyapunov equation `A_cᵀ Δ + Δ A_c + res = 0` (continuous)
/// or the Stein equation `Δ = A_cᵀ Δ A_c + res` (discrete) for the closed loop `A_c` of `x`
/// by Bartels-Stewart, or, should that refuse,
/// which is the doubling iteration with `G = 0` (the squared Smith method); then
/// `res(x + Δ) = O(|Δ|²)`.
fn newton_step(
    kind: Kind,
    p: &Prepared,
    x: &DMatrix<f64>,
    res: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Option<DMatrix<f64>> {
    let nx = p.a.nrows();
    let a_c = closed_loop(kind, p, x)?;
    // Bartels-Stewart on the closed loop's real Schur form (analysis::lyapunov, residual
    // checked there); the doubling iteration with G = 0 if it refuses.
    let solved = match kind {
        Kind::Continuous => solve_continuous_lyapunov(&a_c, res),
        Kind::Discrete => solve_discrete_lyapunov(&a_c, res),
    };
    if let Ok(mut delta) = solved {
        symmetrize(&mut delta);
        return Some(x + delta);
    }
    let lin = Prepared {
        a: a_c,
        g: DMatrix::zeros(nx, nx),
        q: res.clone(),
        q_kernel: DMatrix::zeros(nx, 0),
    };
    let start = match kind {
        Kind::Continuous => cayley(&lin)?,
        Kind::Discrete => (lin.a.clone(), lin.g.clone(), lin.q.clone()),
    };
    let (delta, _) = doubling(start.0, start.1, start.2, opts)?;
    Some(x + delta)
}

/// Relative rank tolerance of the PBH tests.
const PBH_TOL: f64 = 1e-9;

/// The first unstable mode of `A` that is uncontrollable through `B` (PBH:
/// `rank [A - λI, B] < n`), with the smallest singular value found. Costs a Schur form of `A`
/// and an SVD per unstable eigenvalue: used to explain a failure.
fn uncontrollable_mode(
    kind: Kind,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Option<(Complex<f64>, f64)> {
    let nx = a.nrows();
    let scale = a.norm().max(b.norm()).max(1.0);
    for &l in a.complex_eigenvalues().iter() {
        if l.im < 0.0 || !kind.unstable(l, 1e-10) {
            continue; // one of each conjugate pair; stable modes need no test
        }
        let mut m = DMatrix::zeros(nx, nx + b.ncols());
        m.view_mut((0, 0), (nx, nx))
            .copy_from(&a.map(|v| Complex::new(v, 0.0)));
        for i in 0..nx {
            m[(i, i)] -= l;
        }
        m.view_mut((0, nx), (nx, b.ncols()))
            .copy_from(&b.map(|v| Complex::new(v, 0.0)));
        let s = m.singular_values().min();
        if s <= PBH_TOL * scale {
            return Some((l, s));
        }
    }
    None
}

/// The first unstable mode of `A` (on or beyond the stability boundary) that is unobservable
/// through `Q` (PBH: `rank [A - λI; Q] < n`). An unobservable eigenvector lies in `ker Q`,
/// spanned by the orthonormal `Z` (`n x k`), and then `Zᵀ A Z w = λ w` and `(A - λI) Z w = 0`:
/// so only the eigenvalues of the `k x k` matrix `Zᵀ A Z` are candidates, each tested by the
/// smallest singular value of `(A - λI) Z`. Cheap when `Q` has a small kernel, free when
/// `Q > 0`.
fn unobservable_mode(kind: Kind, p: &Prepared) -> Option<(Complex<f64>, f64)> {
    let z = &p.q_kernel;
    if z.ncols() == 0 {
        return None;
    }
    let a = &p.a;
    let scale = a.norm().max(p.q.norm()).max(1.0);
    let az = a * z;
    let compressed = z.transpose() * &az;
    for &l in compressed.complex_eigenvalues().iter() {
        if l.im < 0.0 || !kind.unstable(l, 1e-10) {
            continue;
        }
        let m = az.map(|v| Complex::new(v, 0.0)) - z.map(|v| Complex::new(v, 0.0)) * l;
        let s = m.singular_values().min();
        if s <= PBH_TOL * scale {
            return Some((l, s));
        }
    }
    None
}

fn region(kind: Kind) -> &'static str {
    match kind {
        Kind::Continuous => "Re λ >= 0",
        Kind::Discrete => "|λ| >= 1",
    }
}

fn undetectable_error(kind: Kind, (l, s): (Complex<f64>, f64)) -> Error {
    let boundary = if kind.on_boundary(l, 1e-8) {
        ", on the stability boundary"
    } else {
        ""
    };
    unsupported(
        kind,
        format!(
            "(Q, A) is not detectable: the mode of A at λ = {} ({}{boundary}) is unobservable \
             through Q (smallest singular value of [A - λI; Q] is {s:e})",
            fmt_eig(l),
            region(kind)
        ),
    )
}

fn fmt_eig(l: Complex<f64>) -> String {
    if l.im == 0.0 {
        format!("{}", l.re)
    } else {
        format!("{} ± {}i", l.re, l.im.abs())
    }
}

/// The error after a failed solve: the PBH cause when there is one, else a plain statement.
fn diagnose(kind: Kind, p: &Prepared, b: &DMatrix<f64>, residual: Option<f64>) -> Error {
    if let Some((l, s)) = uncontrollable_mode(kind, &p.a, b) {
        return unsupported(
            kind,
            format!(
                "(A, B) is not stabilizable: the mode of A at λ = {} ({}) is uncontrollable \
                 (smallest singular value of [A - λI, B] is {s:e})",
                fmt_eig(l),
                region(kind)
            ),
        );
    }
    if let Some(mode) = unobservable_mode(kind, p) {
        return undetectable_error(kind, mode);
    }
    match residual {
        Some(r) => unsupported(
            kind,
            format!(
                "the solution's relative residual {r:e} is too large (ill-conditioned problem)"
            ),
        ),
        None => unsupported(
            kind,
            "no stabilizing solution: the doubling iteration did not converge to a stabilizing \
             solution (the Hamiltonian or symplectic pencil has eigenvalues on or near the \
             stability boundary)",
        ),
    }
}
