//! Linear time-invariant systems, the matrix exponential and logarithm, discretization, and
//! linearization.
//!
//! A [`LinearSystem`] is Drake's `LinearSystem`: either continuous,
//!
//! ```text
//! xdot = A x + B u,    y = C x + D u,
//! ```
//!
//! or discrete with one sample time (its state then lives in `x_d`),
//!
//! ```text
//! x[n+1] = A x[n] + B u[n],    y[n] = C x[n] + D u[n].
//! ```
//!
//! Combinations of two linear systems ([`LinearSystem::cascade`], [`LinearSystem::feedback`],
//! [`LinearSystem::parallel`]) are computed on the matrices and stay linear. Feedback follows
//! Drake MATLAB's convention (`FeedbackSystem.m`, `AffineSystem.feedback`): **positive**
//! feedback, `u1 = u + y2`, `u2 = y1`, output `y = y1`.
//!
//! [`expm`] is Higham's scaling and squaring with Padé approximants (2005), [`logm`] is the
//! inverse scaling and squaring method (repeated square roots, then a Padé approximant of
//! `log(I + X)`); [`LinearSystem::discretize`] is the exact zero-order hold computed with Van
//! Loan's block matrix exponential, and [`LinearSystem::to_continuous`] inverts it with
//! [`logm`].
//!
//! [`linearize`] is Drake's `Linearize`: the first-order Taylor expansion of any smooth
//! [`System`] at an equilibrium, in deviation coordinates.
//!
//! ```
//! use drake_core::primitives::lti::LinearSystem;
//! use nalgebra::DMatrix;
//!
//! // Double integrator, zero-order hold with T = 0.1: A_d = [[1, T], [0, 1]], B_d = [T^2/2; T].
//! let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
//! let di = LinearSystem::new("di", m(2, 2, &[0.0, 1.0, 0.0, 0.0]), m(2, 1, &[0.0, 1.0]),
//!     m(1, 2, &[1.0, 0.0]), m(1, 1, &[0.0])).unwrap();
//! let d = di.discretize(0.1).unwrap();
//! assert!((d.b()[(0, 0)] - 0.005).abs() < 1e-15);
//! let back = d.to_continuous().unwrap();
//! assert!((back.a() - di.a()).amax() < 1e-12);
//! ```

use nalgebra::{DMatrix, DVector, Schur};

use crate::error::{Error, Result};
use crate::framework::{Frame, SampleTime, System};

/// How [`LinearSystem::discretize_with`] turns a continuous system into a discrete one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretization {
    /// Zero-order hold: the input is held constant over each period. Exact for piecewise
    /// constant inputs; the discrete state equals the continuous state at the sample hits.
    ZeroOrderHold,
    /// Tustin's bilinear transform (trapezoidal rule). The frequency response is preserved up
    /// to the usual warping. The discrete state is `w = x - (T/2) (I - A T/2)^-1 B u`, equal to
    /// the continuous state `x` whenever `u = 0`.
    Tustin,
}

/// A continuous or discrete linear time-invariant system. See the [module docs](self).
///
/// Invariants (checked by every constructor): `A` is `n x n`, `B` is `n x m`, `C` is `p x n`,
/// `D` is `p x m`, all entries are finite, and a discrete system's sample time has
/// `period > 0` and `0 <= offset < period`.
#[derive(Clone, Debug)]
pub struct LinearSystem {
    name: String,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    sample_time: Option<SampleTime>,
    frames: Option<(Frame, Frame, Frame)>,
    initial_state: Option<Vec<f64>>,
}

pub(crate) fn check_matrix_shapes(
    name: &str,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<()> {
    let n = a.nrows();
    let wrong = |what: &str, expected: String, got: (usize, usize)| {
        Err(Error::invalid(
            name,
            format!("{what} is {}x{}, expected {expected}", got.0, got.1),
        ))
    };
    if a.ncols() != n {
        return wrong("A", format!("square ({n}x{n})"), a.shape());
    }
    let m = b.ncols();
    if b.nrows() != n {
        return wrong("B", format!("{n} rows (A is {n}x{n})"), b.shape());
    }
    let p = c.nrows();
    if c.ncols() != n {
        return wrong("C", format!("{n} columns (A is {n}x{n})"), c.shape());
    }
    if d.shape() != (p, m) {
        return wrong(
            "D",
            format!("{p}x{m} (C has {p} rows, B has {m} columns)"),
            d.shape(),
        );
    }
    for (what, mat) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        if let Some(i) = mat.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                name,
                format!(
                    "{what}[{}, {}] = {} is not finite",
                    i % mat.nrows(),
                    i / mat.nrows(),
                    mat[i]
                ),
            ));
        }
    }
    Ok(())
}

pub(crate) fn check_sample_time(name: &str, st: &SampleTime) -> Result<()> {
    if !(st.period.is_finite() && st.period > 0.0) {
        return Err(Error::invalid(
            name,
            format!("sample period {} must be finite and > 0", st.period),
        ));
    }
    if !(st.offset >= 0.0 && st.offset < st.period) {
        return Err(Error::invalid(
            name,
            format!(
                "sample offset {} must satisfy 0 <= offset < period ({})",
                st.offset, st.period
            ),
        ));
    }
    Ok(())
}

/// The default state frame of a system with `n` states, all discrete or all continuous
/// (the same names as [`System::state_frame`]'s default).
pub(crate) fn default_state_frame(name: &str, n: usize, discrete: bool) -> Frame {
    let names: Vec<String> = (0..n)
        .map(|i| {
            if discrete {
                format!("xd[{i}]")
            } else if n == 1 {
                "x".to_string()
            } else {
                format!("x[{i}]")
            }
        })
        .collect();
    Frame::new(format!("{name}_x"), names)
}

/// Checks that three frames have the given dimensions.
pub(crate) fn check_frames(
    name: &str,
    input: &Frame,
    state: &Frame,
    output: &Frame,
    dims: (usize, usize, usize),
) -> Result<()> {
    for (what, frame, dim) in [
        ("input frame", input, dims.0),
        ("state frame", state, dims.1),
        ("output frame", output, dims.2),
    ] {
        if frame.dim() != dim {
            return Err(Error::WrongSize {
                system: name.to_string(),
                what: format!("{what} {}", frame.name()),
                expected: dim,
                got: frame.dim(),
            });
        }
    }
    Ok(())
}

/// The 1-norm (maximum absolute column sum).
pub(crate) fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `out += M v` on a column-major matrix, without allocating.
#[inline]
pub(crate) fn mul_acc(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let nr = m.nrows();
    if nr == 0 {
        return;
    }
    for (col, &vj) in m.as_slice().chunks_exact(nr).zip(v) {
        for (o, &mij) in out.iter_mut().zip(col) {
            *o += mij * vj;
        }
    }
}

/// Prefixes for the two halves of a combined state frame (the systems' names, made distinct).
pub(crate) fn combination_prefixes(a: &str, b: &str) -> (String, String) {
    if a == b {
        (format!("{a}_1"), format!("{b}_2"))
    } else {
        (a.to_string(), b.to_string())
    }
}

/// The time type of a combination of two systems with the given state counts and sample
/// times: a system without states takes on the other's; otherwise both must agree.
pub(crate) fn combined_sample_time(
    what: &str,
    (a_name, a_n, a_st): (&str, usize, Option<SampleTime>),
    (b_name, b_n, b_st): (&str, usize, Option<SampleTime>),
) -> Result<Option<SampleTime>> {
    if a_n == 0 {
        return Ok(if b_n == 0 { a_st.or(b_st) } else { b_st });
    }
    if b_n == 0 {
        return Ok(a_st);
    }
    let describe = |st: Option<SampleTime>| match st {
        None => "continuous-time".to_string(),
        Some(s) => format!("discrete-time (period {}, offset {})", s.period, s.offset),
    };
    match (a_st, b_st) {
        (None, None) => Ok(None),
        (Some(x), Some(y)) if x.same_as(&y) => Ok(Some(x)),
        _ => Err(Error::invalid(
            a_name,
            format!(
                "cannot {what} '{a_name}' ({}) with '{b_name}' ({}): both must be continuous, \
                 or discrete with the same sample time",
                describe(a_st),
                describe(b_st)
            ),
        )),
    }
}

fn frame_mismatch(from: &str, from_frame: &Frame, to: &str, to_frame: &Frame) -> Error {
    Error::FrameMismatch {
        from_system: from.to_string(),
        from_frame: format!("{from_frame} [{} coordinates]", from_frame.dim()),
        to_system: to.to_string(),
        to_frame: format!("{to_frame} [{} coordinates]", to_frame.dim()),
    }
}

/// Whether a square matrix is numerically singular (smallest singular value at most
/// `dim * eps` times the largest, or the matrix is zero).
pub(crate) fn numerically_singular(m: &DMatrix<f64>) -> bool {
    if m.nrows() == 0 {
        return false;
    }
    let sv = m.clone().svd(false, false).singular_values;
    let max = sv.max();
    let min = sv.min();
    max.is_nan() || max <= 0.0 || min <= (m.nrows() as f64) * f64::EPSILON * max
}

impl LinearSystem {
    /// A continuous-time system `xdot = A x + B u`, `y = C x + D u`.
    ///
    /// Errors ([`Error::InvalidArgument`]) when the shapes are inconsistent (`A` `n x n`, `B`
    /// `n x m`, `C` `p x n`, `D` `p x m`; use `0`-sized matrices for absent parts) or an entry
    /// is not finite.
    pub fn new(
        name: impl Into<String>,
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self> {
        let name = name.into();
        check_matrix_shapes(&name, &a, &b, &c, &d)?;
        Ok(LinearSystem {
            name,
            a,
            b,
            c,
            d,
            sample_time: None,
            frames: None,
            initial_state: None,
        })
    }

    /// A discrete-time system `x[n+1] = A x[n] + B u[n]`, `y = C x + D u`, updating at the hits
    /// of `sample_time` (its states are discrete states `x_d`).
    ///
    /// Errors as [`new`](Self::new), and when the period is not finite and positive or the
    /// offset is not in `[0, period)`.
    pub fn discrete(
        name: impl Into<String>,
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        sample_time: SampleTime,
    ) -> Result<Self> {
        let mut sys = Self::new(name, a, b, c, d)?;
        check_sample_time(&sys.name, &sample_time)?;
        sys.sample_time = Some(sample_time);
        Ok(sys)
    }

    /// A static gain `y = D u` (no states, continuous).
    pub fn gain(name: impl Into<String>, d: DMatrix<f64>) -> Result<Self> {
        let (p, m) = d.shape();
        Self::new(
            name,
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, m),
            DMatrix::zeros(p, 0),
            d,
        )
    }

    /// The same system with explicit input, state and output frames. Errors
    /// ([`Error::WrongSize`]) when a frame's dimension is not `m`, `n` or `p`.
    pub fn with_frames(mut self, input: Frame, state: Frame, output: Frame) -> Result<Self> {
        check_frames(
            &self.name,
            &input,
            &state,
            &output,
            (self.b.ncols(), self.a.nrows(), self.c.nrows()),
        )?;
        self.frames = Some((input, state, output));
        Ok(self)
    }

    /// The same system under another name (frames that were not set explicitly follow the
    /// name).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The same system with a default initial state (returned by
    /// [`System::initial_state`]; zeros otherwise). Errors when the length is not `n` or a
    /// value is not finite.
    pub fn with_initial_state(mut self, x0: &[f64]) -> Result<Self> {
        if x0.len() != self.a.nrows() {
            return Err(Error::WrongSize {
                system: self.name.clone(),
                what: "initial state".into(),
                expected: self.a.nrows(),
                got: x0.len(),
            });
        }
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(&self.name, "initial state is not finite"));
        }
        self.initial_state = Some(x0.to_vec());
        Ok(self)
    }

    /// The state matrix `A` (`n x n`).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// The input matrix `B` (`n x m`).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// The output matrix `C` (`p x n`).
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// The feedthrough matrix `D` (`p x m`).
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// Whether the system is discrete-time.
    pub fn is_discrete(&self) -> bool {
        self.sample_time.is_some()
    }
    /// The sample period, or `0.0` for a continuous-time system (Drake's `time_period()`).
    pub fn period(&self) -> f64 {
        self.sample_time.map_or(0.0, |s| s.period)
    }
    /// The sample time of a discrete-time system, `None` for a continuous one.
    pub fn sample_time(&self) -> Option<SampleTime> {
        self.sample_time
    }
    /// Number of states `n` (continuous or discrete).
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// The zero-order-hold discretization with the given period (and offset 0): exactly
    /// `A_d = e^{A T}`, `B_d = int_0^T e^{A s} ds B`, `C_d = C`, `D_d = D`, computed as the
    /// top blocks of `expm([[A, B], [0, 0]] T)` (Van Loan). Frames and name are kept.
    ///
    /// Errors when the system is already discrete or the period is not finite and positive.
    pub fn discretize(&self, period: f64) -> Result<Self> {
        self.discretize_with(period, Discretization::ZeroOrderHold)
    }

    /// The discretization with the given period (offset 0) by the given method. See
    /// [`Discretization`] for what the discrete state means. Errors as
    /// [`discretize`](Self::discretize), and for Tustin when `I - A T/2` is singular.
    pub fn discretize_with(&self, period: f64, method: Discretization) -> Result<Self> {
        if self.is_discrete() {
            return Err(Error::invalid(
                &self.name,
                "discretize: the system is already discrete-time",
            ));
        }
        let st = SampleTime::periodic(period);
        check_sample_time(&self.name, &st)?;
        let n = self.order();
        let (ad, bd, cd, dd) = match method {
            Discretization::ZeroOrderHold => {
                let (ad, bd) = zoh_blocks(&self.a, &self.b, period)
                    .map_err(|e| rename_error(e, &self.name))?;
                (ad, bd, self.c.clone(), self.d.clone())
            }
            Discretization::Tustin => {
                let half = 0.5 * period;
                let mm = DMatrix::identity(n, n) - &self.a * half;
                let lu = mm.clone().lu();
                let singular = || {
                    Error::invalid(
                        &self.name,
                        format!("Tustin: I - A T/2 is singular for T = {period}"),
                    )
                };
                if numerically_singular(&mm) {
                    return Err(singular());
                }
                let ad = lu
                    .solve(&(DMatrix::identity(n, n) + &self.a * half))
                    .ok_or_else(singular)?;
                let minv_b = lu.solve(&self.b).ok_or_else(singular)?;
                let bd = lu.solve(&minv_b).ok_or_else(singular)? * period;
                let dd = &self.d + &self.c * &minv_b * half;
                (ad, bd, self.c.clone(), dd)
            }
        };
        let mut out = Self::discrete(self.name.clone(), ad, bd, cd, dd, st)?;
        out.frames = self.frames.clone();
        out.initial_state = self.initial_state.clone();
        Ok(out)
    }

    /// The continuous-time system whose zero-order-hold discretization with this system's
    /// period is this system (the inverse of [`discretize`](Self::discretize)): `[[A, B],
    /// [0, 0]] = logm([[A_d, B_d], [0, I]]) / T`, `C`, `D` kept.
    ///
    /// The principal logarithm is used, so a continuous system whose eigenvalues have
    /// imaginary parts beyond the Nyquist band `|Im| < pi / T` is not recovered (it aliases
    /// to one inside the band). Errors when the system is continuous, or when `A_d` has an
    /// eigenvalue on the closed negative real axis (including `0`: singular `A_d`), where no
    /// real continuous-time system has this discretization.
    pub fn to_continuous(&self) -> Result<Self> {
        let Some(st) = self.sample_time else {
            return Err(Error::invalid(
                &self.name,
                "to_continuous: the system is already continuous-time",
            ));
        };
        let n = self.order();
        let m = self.b.ncols();
        let mut block = DMatrix::zeros(n + m, n + m);
        block.view_mut((0, 0), (n, n)).copy_from(&self.a);
        block.view_mut((0, n), (n, m)).copy_from(&self.b);
        block
            .view_mut((n, n), (m, m))
            .copy_from(&DMatrix::identity(m, m));
        // Check A_d itself so that the message names A_d rather than the block matrix.
        check_log_spectrum(&self.a).map_err(|msg| {
            Error::invalid(
                &self.name,
                format!("to_continuous: A_d {msg}; no real continuous-time system has this zero-order-hold discretization"),
            )
        })?;
        let l = logm(&block).map_err(|e| rename_error(e, &self.name))? / st.period;
        let a = l.view((0, 0), (n, n)).into_owned();
        let b = l.view((0, n), (n, m)).into_owned();
        let mut out = Self::new(self.name.clone(), a, b, self.c.clone(), self.d.clone())?;
        out.frames = self.frames.clone();
        out.initial_state = self.initial_state.clone();
        Ok(out)
    }

    fn frames_or_default(&self) -> (Frame, Frame, Frame) {
        match &self.frames {
            Some(f) => f.clone(),
            None => (self.input_frame(), self.state_frame(), self.output_frame()),
        }
    }

    /// The cascade (series) combination: `a`'s output drives `b`'s input. With
    /// `x = [x_a; x_b]`:
    ///
    /// ```text
    /// A = [[A_a, 0], [B_b C_a, A_b]],  B = [B_a; B_b D_a],
    /// C = [D_b C_a, C_b],              D = D_b D_a.
    /// ```
    ///
    /// Input frame: `a`'s; output frame: `b`'s; state frame: both, prefixed with the systems'
    /// names. Name: `"{a}_cascade_{b}"`.
    ///
    /// Errors: [`Error::FrameMismatch`] (naming both systems) when `a` has a different number
    /// of outputs than `b` has inputs; [`Error::InvalidArgument`] when one is continuous and
    /// the other discrete, or their sample times differ (a system without states combines
    /// with either).
    pub fn cascade(a: &LinearSystem, b: &LinearSystem) -> Result<LinearSystem> {
        if a.c.nrows() != b.b.ncols() {
            return Err(frame_mismatch(
                &a.name,
                &a.output_frame(),
                &b.name,
                &b.input_frame(),
            ));
        }
        let st = combined_sample_time(
            "cascade",
            (&a.name, a.order(), a.sample_time),
            (&b.name, b.order(), b.sample_time),
        )?;
        let (na, nb) = (a.order(), b.order());
        let m = a.b.ncols();
        let p = b.c.nrows();
        let mut am = DMatrix::zeros(na + nb, na + nb);
        am.view_mut((0, 0), (na, na)).copy_from(&a.a);
        am.view_mut((na, 0), (nb, na)).copy_from(&(&b.b * &a.c));
        am.view_mut((na, na), (nb, nb)).copy_from(&b.a);
        let mut bm = DMatrix::zeros(na + nb, m);
        bm.view_mut((0, 0), (na, m)).copy_from(&a.b);
        bm.view_mut((na, 0), (nb, m)).copy_from(&(&b.b * &a.d));
        let mut cm = DMatrix::zeros(p, na + nb);
        cm.view_mut((0, 0), (p, na)).copy_from(&(&b.d * &a.c));
        cm.view_mut((0, na), (p, nb)).copy_from(&b.c);
        let dm = &b.d * &a.d;
        let name = format!("{}_cascade_{}", a.name, b.name);
        Self::combine(name, st, (am, bm, cm, dm), a, b, |fa, fb| {
            (fa.0.clone(), fb.2.clone())
        })
    }

    /// The feedback combination, with Drake MATLAB's sign convention (**positive** feedback,
    /// as in `FeedbackSystem.m` and `AffineSystem.feedback`): `a`'s output drives `b`'s input
    /// and `b`'s output is *added* to the external input of `a`:
    ///
    /// ```text
    /// u_a = u + y_b,   u_b = y_a,   y = y_a.
    /// ```
    ///
    /// For negative feedback, negate `b` (e.g. its `C` and `D`). With `E = (I - D_b D_a)^-1`
    /// and `x = [x_a; x_b]`:
    ///
    /// ```text
    /// A = [[A_a + B_a E D_b C_a,          B_a E C_b            ],
    ///      [B_b (C_a + D_a E D_b C_a),    A_b + B_b D_a E C_b  ]],
    /// B = [B_a E; B_b D_a E],   C = [C_a + D_a E D_b C_a, D_a E C_b],   D = D_a E.
    /// ```
    ///
    /// (Drake MATLAB refuses whenever both systems have direct feedthrough; here the loop is
    /// solved whenever it is well posed, and the formulas reduce to Drake's when `D_a = 0` or
    /// `D_b = 0`.) Input and output frames: `a`'s; state frame: both, prefixed. Name:
    /// `"{a}_feedback_{b}"`.
    ///
    /// Errors: [`Error::FrameMismatch`] when `b`'s inputs don't match `a`'s outputs or `b`'s
    /// outputs don't match `a`'s inputs; [`Error::AlgebraicLoop`] naming both systems when
    /// `I - D_a D_b` is (numerically) singular; [`Error::InvalidArgument`] when the time types
    /// or sample times differ.
    pub fn feedback(a: &LinearSystem, b: &LinearSystem) -> Result<LinearSystem> {
        if a.c.nrows() != b.b.ncols() {
            return Err(frame_mismatch(
                &a.name,
                &a.output_frame(),
                &b.name,
                &b.input_frame(),
            ));
        }
        if b.c.nrows() != a.b.ncols() {
            return Err(frame_mismatch(
                &b.name,
                &b.output_frame(),
                &a.name,
                &a.input_frame(),
            ));
        }
        let st = combined_sample_time(
            "feedback-connect",
            (&a.name, a.order(), a.sample_time),
            (&b.name, b.order(), b.sample_time),
        )?;
        let (na, nb) = (a.order(), b.order());
        let m = a.b.ncols();
        let p = a.c.nrows();
        let loop_matrix = DMatrix::identity(m, m) - &b.d * &a.d;
        let algebraic_loop = || Error::AlgebraicLoop {
            systems: vec![a.name.clone(), b.name.clone()],
        };
        if numerically_singular(&loop_matrix) {
            return Err(algebraic_loop());
        }
        let e = loop_matrix.try_inverse().ok_or_else(algebraic_loop)?;
        let de = &a.d * &e; // D_a E
        let c1 = &a.c + &de * &b.d * &a.c; // C_a + D_a E D_b C_a
        let c2 = &de * &b.c; // D_a E C_b
        let mut am = DMatrix::zeros(na + nb, na + nb);
        am.view_mut((0, 0), (na, na))
            .copy_from(&(&a.a + &a.b * &e * &b.d * &a.c));
        am.view_mut((0, na), (na, nb))
            .copy_from(&(&a.b * &e * &b.c));
        am.view_mut((na, 0), (nb, na)).copy_from(&(&b.b * &c1));
        am.view_mut((na, na), (nb, nb))
            .copy_from(&(&b.a + &b.b * &c2));
        let mut bm = DMatrix::zeros(na + nb, m);
        bm.view_mut((0, 0), (na, m)).copy_from(&(&a.b * &e));
        bm.view_mut((na, 0), (nb, m)).copy_from(&(&b.b * &de));
        let mut cm = DMatrix::zeros(p, na + nb);
        cm.view_mut((0, 0), (p, na)).copy_from(&c1);
        cm.view_mut((0, na), (p, nb)).copy_from(&c2);
        let name = format!("{}_feedback_{}", a.name, b.name);
        Self::combine(name, st, (am, bm, cm, de), a, b, |fa, _| {
            (fa.0.clone(), fa.2.clone())
        })
    }

    /// The parallel combination as in Drake MATLAB's `AffineSystem.parallel`: the two systems
    /// side by side, inputs stacked `u = [u_a; u_b]`, outputs stacked `y = [y_a; y_b]`, state
    /// `x = [x_a; x_b]`, all matrices block diagonal. (For the sum `y_a + y_b` of two systems
    /// sharing an input, cascade a gain.) Name: `"{a}_parallel_{b}"`. Errors when the time
    /// types or sample times differ.
    pub fn parallel(a: &LinearSystem, b: &LinearSystem) -> Result<LinearSystem> {
        let st = combined_sample_time(
            "combine in parallel",
            (&a.name, a.order(), a.sample_time),
            (&b.name, b.order(), b.sample_time),
        )?;
        let blk = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
            let mut out = DMatrix::zeros(x.nrows() + y.nrows(), x.ncols() + y.ncols());
            out.view_mut((0, 0), x.shape()).copy_from(x);
            out.view_mut(x.shape(), y.shape()).copy_from(y);
            out
        };
        let mats = (
            blk(&a.a, &b.a),
            blk(&a.b, &b.b),
            blk(&a.c, &b.c),
            blk(&a.d, &b.d),
        );
        let name = format!("{}_parallel_{}", a.name, b.name);
        let (pa, pb) = combination_prefixes(&a.name, &b.name);
        Self::combine(name.clone(), st, mats, a, b, |fa, fb| {
            (
                Frame::concat(
                    format!("{name}_u"),
                    &[(Some(pa.as_str()), &fa.0), (Some(pb.as_str()), &fb.0)],
                ),
                Frame::concat(
                    format!("{name}_y"),
                    &[(Some(pa.as_str()), &fa.2), (Some(pb.as_str()), &fb.2)],
                ),
            )
        })
    }

    fn combine(
        name: String,
        st: Option<SampleTime>,
        (am, bm, cm, dm): (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
        a: &LinearSystem,
        b: &LinearSystem,
        io_frames: impl FnOnce(&(Frame, Frame, Frame), &(Frame, Frame, Frame)) -> (Frame, Frame),
    ) -> Result<LinearSystem> {
        let fa = a.frames_or_default();
        let fb = b.frames_or_default();
        let (pa, pb) = combination_prefixes(&a.name, &b.name);
        let state = Frame::concat(
            format!("{name}_x"),
            &[(Some(pa.as_str()), &fa.1), (Some(pb.as_str()), &fb.1)],
        );
        let (input, output) = io_frames(&fa, &fb);
        let sys = match st {
            Some(st) => Self::discrete(name, am, bm, cm, dm, st)?,
            None => Self::new(name, am, bm, cm, dm)?,
        };
        let mut sys = sys.with_frames(input, state, output)?;
        if a.initial_state.is_some() || b.initial_state.is_some() {
            let mut x0 = a.initial_state.clone().unwrap_or(vec![0.0; a.order()]);
            x0.extend(b.initial_state.clone().unwrap_or(vec![0.0; b.order()]));
            sys.initial_state = Some(x0);
        }
        Ok(sys)
    }
}

fn rename_error(e: Error, name: &str) -> Error {
    match e {
        Error::InvalidArgument { message, .. } => Error::invalid(name, message),
        other => other,
    }
}

/// `(A_d, B_d)` of the zero-order hold of `(A, B)` over `period`.
pub(crate) fn zoh_blocks(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    period: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let m = b.ncols();
    let mut block = DMatrix::zeros(n + m, n + m);
    block.view_mut((0, 0), (n, n)).copy_from(&(a * period));
    block.view_mut((0, n), (n, m)).copy_from(&(b * period));
    let e = expm(&block)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

impl System for LinearSystem {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> crate::framework::SystemKind {
        crate::framework::SystemKind::LINEAR
    }
    fn structured(&self, form: std::any::TypeId) -> Option<&dyn std::any::Any> {
        crate::framework::structured_self(self, form)
    }
    fn num_continuous_states(&self) -> usize {
        if self.is_discrete() {
            0
        } else {
            self.a.nrows()
        }
    }
    fn num_discrete_states(&self) -> usize {
        if self.is_discrete() {
            self.a.nrows()
        } else {
            0
        }
    }
    fn num_inputs(&self) -> usize {
        self.b.ncols()
    }
    fn num_outputs(&self) -> usize {
        self.c.nrows()
    }
    /// `D != 0`.
    fn direct_feedthrough(&self) -> bool {
        self.d.iter().any(|&v| v != 0.0)
    }
    /// `D[output, input] != 0` (false out of range).
    fn feedthrough(&self, output: usize, input: usize) -> bool {
        self.d.get((output, input)).is_some_and(|&v| v != 0.0)
    }
    fn time_invariant(&self) -> bool {
        true
    }
    fn is_smooth(&self) -> bool {
        true
    }
    /// The one sample time of a discrete system with states; empty otherwise.
    fn sample_times(&self) -> Vec<SampleTime> {
        match self.sample_time {
            Some(st) if self.order() > 0 => vec![st],
            _ => Vec::new(),
        }
    }
    fn input_frame(&self) -> Frame {
        match &self.frames {
            Some(f) => f.0.clone(),
            None => Frame::indexed(format!("{}_u", self.name), "u", self.b.ncols()),
        }
    }
    fn state_frame(&self) -> Frame {
        match &self.frames {
            Some(f) => f.1.clone(),
            None => default_state_frame(&self.name, self.order(), self.is_discrete()),
        }
    }
    fn output_frame(&self) -> Frame {
        match &self.frames {
            Some(f) => f.2.clone(),
            None => Frame::indexed(format!("{}_y", self.name), "y", self.c.nrows()),
        }
    }
    fn initial_state(&self, _t0: f64, _u: &[f64], x: &mut [f64]) {
        match &self.initial_state {
            Some(x0) => x.copy_from_slice(x0),
            None => x.fill(0.0),
        }
    }
    /// `xdot = A x + B u` (nothing for a discrete system).
    #[inline]
    fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xcdot: &mut [f64]) -> Result<()> {
        if !self.is_discrete() {
            xcdot.fill(0.0);
            mul_acc(&self.a, x, xcdot);
            mul_acc(&self.b, u, xcdot);
        }
        Ok(())
    }
    /// `x_d+ = A x + B u` for a discrete system (nothing for a continuous one).
    fn update(
        &self,
        _t: f64,
        _hits: &[usize],
        x: &[f64],
        u: &[f64],
        xd_next: &mut [f64],
    ) -> Result<()> {
        if self.is_discrete() {
            xd_next.fill(0.0);
            mul_acc(&self.a, x, xd_next);
            mul_acc(&self.b, u, xd_next);
        }
        Ok(())
    }
    /// `y = C x + D u`.
    #[inline]
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) -> Result<()> {
        y.fill(0.0);
        mul_acc(&self.c, x, y);
        mul_acc(&self.d, u, y);
        Ok(())
    }
    /// Exact: `A` and `B` for a continuous system (a discrete one has no continuous
    /// dynamics, so there is nothing to write).
    fn dynamics_jacobian(
        &self,
        _t: f64,
        _x: &[f64],
        _u: &[f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<bool> {
        if !self.is_discrete() {
            dfdx.copy_from_slice(self.a.as_slice());
            dfdu.copy_from_slice(self.b.as_slice());
        }
        Ok(true)
    }
    /// Exact: `C` and `D`.
    fn output_jacobian(
        &self,
        _t: f64,
        _x: &[f64],
        _u: &[f64],
        dgdx: &mut [f64],
        dgdu: &mut [f64],
    ) -> Result<bool> {
        dgdx.copy_from_slice(self.c.as_slice());
        dgdu.copy_from_slice(self.d.as_slice());
        Ok(true)
    }
}

// ---------------------------------------------------------------------------------------------
// Matrix exponential and logarithm.

fn check_square_finite(what: &str, a: &DMatrix<f64>) -> Result<()> {
    if a.nrows() != a.ncols() {
        return Err(Error::invalid(
            what,
            format!("matrix is {}x{}, expected square", a.nrows(), a.ncols()),
        ));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(what, "matrix has a non-finite entry"));
    }
    Ok(())
}

/// Padé coefficients `b_0..b_m` of the `[m/m]` approximant of `e^x` (Higham 2005, table 2.3).
fn pade_coefficients(m: usize) -> &'static [f64] {
    match m {
        3 => &[120.0, 60.0, 12.0, 1.0],
        5 => &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
        7 => &[
            17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
        ],
        9 => &[
            17643225600.0,
            8821612800.0,
            2075673600.0,
            302702400.0,
            30270240.0,
            2162160.0,
            110880.0,
            3960.0,
            90.0,
            1.0,
        ],
        _ => &[
            64764752532480000.0,
            32382376266240000.0,
            7771770303897600.0,
            1187353796428800.0,
            129060195264000.0,
            10559470521600.0,
            670442572800.0,
            33522128640.0,
            1323241920.0,
            40840800.0,
            960960.0,
            16380.0,
            182.0,
            1.0,
        ],
    }
}

/// The matrix exponential `e^A` of a square matrix, by scaling and squaring with Padé
/// approximants (N. J. Higham, "The scaling and squaring method for the matrix exponential
/// revisited", SIAM J. Matrix Anal. Appl. 26(4), 2005, Algorithm 2.3): the Padé degree
/// `m in {3, 5, 7, 9, 13}` is the smallest whose bound `theta_m` covers `||A||_1`; beyond
/// `theta_13`, `A` is scaled by `2^-s` and the degree-13 approximant squared `s` times. The
/// backward error is at most the unit roundoff in exact arithmetic.
///
/// Errors ([`Error::InvalidArgument`], system `"expm"`) when `A` is not square or has a
/// non-finite entry, or when the Padé denominator is singular (not expected for finite `A`).
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check_square_finite("expm", a)?;
    let n = a.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    const THETA: [(usize, f64); 4] = [
        (3, 1.495585217958292e-2),
        (5, 2.53939833006323e-1),
        (7, 9.504178996162932e-1),
        (9, 2.097847961257068e0),
    ];
    const THETA_13: f64 = 5.371920351148152;
    let norm = norm1(a);
    let ident = DMatrix::<f64>::identity(n, n);
    let solve = |u: &DMatrix<f64>, v: &DMatrix<f64>| {
        (v - u)
            .lu()
            .solve(&(v + u))
            .ok_or_else(|| Error::invalid("expm", "Padé denominator is singular"))
    };
    for &(m, theta) in &THETA {
        if norm <= theta {
            let b = pade_coefficients(m);
            let a2 = a * a;
            let mut pow = ident.clone(); // A^{2j}
            let mut u_inner = DMatrix::zeros(n, n);
            let mut v = DMatrix::zeros(n, n);
            for j in 0..=m / 2 {
                if j > 0 {
                    pow = &pow * &a2;
                }
                v += &pow * b[2 * j];
                if 2 * j < m {
                    u_inner += &pow * b[2 * j + 1];
                }
            }
            let u = a * u_inner;
            return solve(&u, &v);
        }
    }
    let s = if norm > THETA_13 {
        (norm / THETA_13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let a = a * 2f64.powi(-s);
    let b = pade_coefficients(13);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_inner = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9])
        + &a6 * b[7]
        + &a4 * b[5]
        + &a2 * b[3]
        + &ident * b[1];
    let u = &a * u_inner;
    let v = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8])
        + &a6 * b[6]
        + &a4 * b[4]
        + &a2 * b[2]
        + &ident * b[0];
    let mut r = solve(&u, &v)?;
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}

/// Checks that a matrix has no eigenvalue on the closed negative real axis; returns a
/// description of the offending eigenvalue otherwise.
fn check_log_spectrum(a: &DMatrix<f64>) -> std::result::Result<(), String> {
    let n = a.nrows();
    if n == 0 {
        return Ok(());
    }
    let scale = norm1(a);
    if scale <= 0.0 {
        return Err("is zero (singular)".into());
    }
    let schur = Schur::try_new(a.clone(), f64::EPSILON, 10_000 + 100 * n)
        .ok_or_else(|| "eigenvalue computation did not converge".to_string())?;
    for lambda in schur.complex_eigenvalues().iter() {
        let mag = lambda.norm();
        if mag <= 1e-13 * scale {
            return Err(format!(
                "is singular (eigenvalue {:e} + {:e}i)",
                lambda.re, lambda.im
            ));
        }
        // Eigenvalues of defective matrices are perturbed by O(sqrt(eps)); treat those within
        // 1e-7 relative of the negative real axis as on it.
        if lambda.re < 0.0 && lambda.im.abs() <= 1e-7 * mag {
            return Err(format!(
                "has an eigenvalue on the negative real axis ({} + {}i)",
                lambda.re, lambda.im
            ));
        }
    }
    Ok(())
}

/// Principal square root by the product form of the Denman-Beavers iteration (Higham,
/// Functions of Matrices, eq. 6.17).
fn sqrtm_db(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let ident = DMatrix::<f64>::identity(n, n);
    let mut m = a.clone();
    let mut y = a.clone();
    let mut prev = f64::INFINITY;
    for _ in 0..100 {
        let minv = m
            .clone()
            .try_inverse()
            .ok_or_else(|| Error::invalid("logm", "singular matrix in the square root"))?;
        y = &y * (&ident + &minv) * 0.5;
        m = (&ident + (&m + &minv) * 0.5) * 0.5;
        let r = norm1(&(&m - &ident));
        if r <= 4.0 * (n as f64) * f64::EPSILON || (r < 1e-8 && r >= 0.5 * prev) {
            return Ok(y);
        }
        prev = r;
    }
    Err(Error::invalid(
        "logm",
        "square root iteration did not converge",
    ))
}

/// Gauss-Legendre nodes and weights on `[0, 1]`, by Newton's method on `P_k`.
fn gauss_legendre_01(k: usize) -> Vec<(f64, f64)> {
    (0..k)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (k as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // P_k(x) and P_k'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for j in 2..=k {
                    let p2 = ((2 * j - 1) as f64 * x * p1 - (j - 1) as f64 * p0) / j as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = k as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() <= 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (x + 1.0), 0.5 * w)
        })
        .collect()
}

/// The principal matrix logarithm of a square matrix with no eigenvalue on the closed negative
/// real axis, by inverse scaling and squaring (Kenney-Laub; Higham, Functions of Matrices,
/// ch. 11): `s` square roots (Denman-Beavers) bring `X = A^{1/2^s}` within `||X - I||_1 <=
/// 0.25`, then `log(X)` is the `[8/8]` Padé approximant of `log(I + Y)`, evaluated as the
/// 8-point Gauss-Legendre rule for `int_0^1 Y (I + tY)^-1 dt` (whose truncation error is below
/// the unit roundoff there), and `log(A) = 2^s log(X)`.
///
/// Errors ([`Error::InvalidArgument`], system `"logm"`) when `A` is not square or not finite,
/// is singular (an eigenvalue of modulus at most `1e-13 ||A||_1`), or has an eigenvalue on the
/// negative real axis (no real principal logarithm exists; eigenvalues with negative real part
/// and `|Im| <= 1e-7 |lambda|` count as on it, since those of a defective matrix are perturbed
/// by about `sqrt(eps)`), or an iteration fails to converge.
pub fn logm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check_square_finite("logm", a)?;
    let n = a.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    check_log_spectrum(a).map_err(|msg| {
        Error::invalid("logm", format!("matrix {msg}: no real principal logarithm"))
    })?;
    let ident = DMatrix::<f64>::identity(n, n);
    let mut x = a.clone();
    let mut s = 0;
    while norm1(&(&x - &ident)) > 0.25 {
        x = sqrtm_db(&x)?;
        s += 1;
        if s > 64 {
            return Err(Error::invalid("logm", "too many square roots"));
        }
    }
    let y = &x - &ident;
    let mut l = DMatrix::zeros(n, n);
    for (t, w) in gauss_legendre_01(8) {
        let term = (&ident + &y * t)
            .lu()
            .solve(&y)
            .ok_or_else(|| Error::invalid("logm", "singular matrix in the Padé approximant"))?;
        l += term * w;
    }
    Ok(l * 2f64.powi(s))
}

// ---------------------------------------------------------------------------------------------
// Linearization.

/// The first-order data of a system at a point: values and Jacobians of the dynamics (or of
/// the update, for a discrete system) and of the output.
pub(crate) struct FirstOrder {
    pub sample_time: Option<SampleTime>,
    /// `f(t0, x0, u0)` (continuous) or `x_d+(t0, x0, u0)` (discrete).
    pub f0: DVector<f64>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub y0: DVector<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

/// The time type of a system that an approximation can represent: purely continuous, or
/// purely discrete with one sample time.
pub(crate) fn single_time_type<S: System + ?Sized>(sys: &S) -> Result<Option<SampleTime>> {
    let (nc, nd) = (sys.num_continuous_states(), sys.num_discrete_states());
    if nc > 0 && nd > 0 {
        return Err(Error::Unsupported {
            system: sys.name().to_string(),
            message: format!(
                "approximation of a system with both continuous ({nc}) and discrete ({nd}) states"
            ),
        });
    }
    if nd > 0 {
        let st = sys.sample_times();
        if st.len() != 1 {
            return Err(Error::Unsupported {
                system: sys.name().to_string(),
                message: format!(
                    "approximation of a discrete system with {} sample times (exactly one supported)",
                    st.len()
                ),
            });
        }
        return Ok(Some(st[0]));
    }
    Ok(None)
}

/// Checks an operating point's sizes and finiteness and the system's smoothness.
pub(crate) fn check_operating_point<S: System + ?Sized>(
    sys: &S,
    what: &str,
    x0: &[f64],
    u0: &[f64],
) -> Result<()> {
    if !sys.is_smooth() {
        return Err(Error::Unsupported {
            system: sys.name().to_string(),
            message: format!("{what} needs a smooth system (is_smooth() is false)"),
        });
    }
    for (which, v, n) in [
        ("operating state", x0, sys.num_states()),
        ("operating input", u0, sys.num_inputs()),
    ] {
        if v.len() != n {
            return Err(Error::WrongSize {
                system: sys.name().to_string(),
                what: which.to_string(),
                expected: n,
                got: v.len(),
            });
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid(
                sys.name(),
                format!("{what}: {which} is not finite"),
            ));
        }
    }
    Ok(())
}

/// Evaluates the state function of a system: the dynamics (continuous) or the update with the
/// one rate hitting (discrete).
pub(crate) fn eval_state_fn<S: System + ?Sized>(
    sys: &S,
    discrete: bool,
    t: f64,
    x: &[f64],
    u: &[f64],
    out: &mut [f64],
) -> Result<()> {
    if discrete {
        sys.update(t, &[0], x, u, out)
    } else {
        sys.dynamics(t, x, u, out)
    }
}

/// Central-difference Jacobian of `fun(x, u) -> out` (`rows` outputs) with respect to `[x; u]`,
/// with step `sqrt(eps) max(1, |z_i|)`.
fn fd_jacobian(
    rows: usize,
    x0: &[f64],
    u0: &[f64],
    mut fun: impl FnMut(&[f64], &[f64], &mut [f64]) -> Result<()>,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let (nx, nu) = (x0.len(), u0.len());
    let mut jx = DMatrix::zeros(rows, nx);
    let mut ju = DMatrix::zeros(rows, nu);
    let mut x = x0.to_vec();
    let mut u = u0.to_vec();
    let mut fp = vec![0.0; rows];
    let mut fm = vec![0.0; rows];
    let sqrt_eps = f64::EPSILON.sqrt();
    for k in 0..nx + nu {
        let z0 = if k < nx { x0[k] } else { u0[k - nx] };
        let h = sqrt_eps * z0.abs().max(1.0);
        let set = |x: &mut Vec<f64>, u: &mut Vec<f64>, v: f64| {
            if k < nx {
                x[k] = v;
            } else {
                u[k - nx] = v;
            }
        };
        let (zp, zm) = (z0 + h, z0 - h);
        set(&mut x, &mut u, zp);
        fun(&x, &u, &mut fp)?;
        set(&mut x, &mut u, zm);
        fun(&x, &u, &mut fm)?;
        set(&mut x, &mut u, z0);
        let col = if k < nx {
            jx.column_mut(k)
        } else {
            ju.column_mut(k - nx)
        };
        let mut col = col;
        for i in 0..rows {
            col[i] = (fp[i] - fm[i]) / (zp - zm);
        }
    }
    Ok((jx, ju))
}

/// Values and Jacobians of a smooth, purely continuous or purely discrete system at
/// `(t0, x0, u0)`: the user Jacobians when the system provides them, else central differences.
pub(crate) fn first_order<S: System + ?Sized>(
    sys: &S,
    what: &str,
    t0: f64,
    x0: &[f64],
    u0: &[f64],
) -> Result<FirstOrder> {
    check_operating_point(sys, what, x0, u0)?;
    let st = single_time_type(sys)?;
    let discrete = st.is_some();
    let n = sys.num_states();
    let m = sys.num_inputs();
    let p = sys.num_outputs();
    let mut f0 = DVector::zeros(n);
    eval_state_fn(sys, discrete, t0, x0, u0, f0.as_mut_slice())?;
    let mut y0 = DVector::zeros(p);
    sys.output(t0, x0, u0, y0.as_mut_slice())?;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, m);
    let provided =
        !discrete && sys.dynamics_jacobian(t0, x0, u0, a.as_mut_slice(), b.as_mut_slice())?;
    if !provided {
        (a, b) = fd_jacobian(n, x0, u0, |x, u, out| {
            eval_state_fn(sys, discrete, t0, x, u, out)
        })?;
    }
    let mut c = DMatrix::zeros(p, n);
    let mut d = DMatrix::zeros(p, m);
    if !sys.output_jacobian(t0, x0, u0, c.as_mut_slice(), d.as_mut_slice())? {
        (c, d) = fd_jacobian(p, x0, u0, |x, u, out| sys.output(t0, x, u, out))?;
    }
    Ok(FirstOrder {
        sample_time: st,
        f0,
        a,
        b,
        y0,
        c,
        d,
    })
}

/// Drake's `Linearize` with the default equilibrium tolerance `1e-6`; see
/// [`linearize_with_tolerance`].
pub fn linearize<S: System + ?Sized>(
    system: &S,
    t0: f64,
    x0: &[f64],
    u0: &[f64],
) -> Result<LinearSystem> {
    linearize_with_tolerance(system, t0, x0, u0, 1e-6)
}

/// Drake's `Linearize`: the first-order Taylor expansion of `system` about the equilibrium
/// `(t0, x0, u0)`, as a [`LinearSystem`] in **deviation coordinates**: its state is
/// `x - x0`, its input `u - u0`, its output `y - y0` with `y0 = g(t0, x0, u0)`.
///
/// `A = df/dx`, `B = df/du`, `C = dg/dx`, `D = dg/du` at the point, from the system's
/// [`dynamics_jacobian`](System::dynamics_jacobian) / [`output_jacobian`](System::output_jacobian)
/// when they return `Ok(true)`, else from central differences with step
/// `sqrt(eps) max(1, |z_i|)` (absolute error about `1e-8` times the scale of `f`). A discrete
/// system is linearized through its update `x_d+ = f_d(t0, x, u)` (always by differences) and
/// gives a discrete [`LinearSystem`] with the same sample time. Frames are the system's (with
/// deviation values); the name is `"{name}_linearized"`.
///
/// Errors: [`Error::Unsupported`] when `is_smooth()` is false, when the system has both
/// continuous and discrete states, or several sample times; [`Error::WrongSize`] for wrong
/// `x0`/`u0` lengths; [`Error::InvalidArgument`] when `(x0, u0)` is not an equilibrium within
/// `tolerance` (max-norm of `f(t0, x0, u0)`, or of `x_d+ - x0` for a discrete system; pass
/// `f64::INFINITY` to skip the check, or use
/// [`first_order_taylor_approximation`](crate::primitives::affine::first_order_taylor_approximation)
/// for an affine model about any point); errors of the system's own functions.
pub fn linearize_with_tolerance<S: System + ?Sized>(
    system: &S,
    t0: f64,
    x0: &[f64],
    u0: &[f64],
    tolerance: f64,
) -> Result<LinearSystem> {
    let fo = first_order(system, "linearize", t0, x0, u0)?;
    let residual = match fo.sample_time {
        None => fo.f0.amax(),
        Some(_) => fo
            .f0
            .iter()
            .zip(x0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max),
    };
    if residual.is_nan() || residual > tolerance {
        return Err(Error::invalid(
            system.name(),
            format!(
                "linearize: (x0, u0) is not an equilibrium (|residual| = {residual:e} > {tolerance:e}); \
                 use first_order_taylor_approximation for an affine approximation"
            ),
        ));
    }
    let name = format!("{}_linearized", system.name());
    let sys = match fo.sample_time {
        Some(st) => LinearSystem::discrete(name, fo.a, fo.b, fo.c, fo.d, st)?,
        None => LinearSystem::new(name, fo.a, fo.b, fo.c, fo.d)?,
    };
    sys.with_frames(
        system.input_frame(),
        system.state_frame(),
        system.output_frame(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, data)
    }

    fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        assert_eq!(a.shape(), b.shape());
        (a - b).amax()
    }

    /// Tiny deterministic PRNG (SplitMix64) for test data.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        fn matrix(&mut self, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
            DMatrix::from_fn(r, c, |_, _| scale * self.next())
        }
    }

    fn expm_series(a: &DMatrix<f64>) -> DMatrix<f64> {
        let n = a.nrows();
        let mut sum = DMatrix::identity(n, n);
        let mut term = DMatrix::identity(n, n);
        for k in 1..60 {
            term = &term * a / k as f64;
            sum += &term;
        }
        sum
    }

    #[test]
    fn expm_matches_series_for_small_matrices() {
        let mut rng = Rng(1);
        // Norms spanning every Padé degree (3, 5, 7, 9, 13 with and without scaling).
        for &scale in &[0.001, 0.05, 0.2, 0.5, 1.0, 1.5] {
            for n in 1..5 {
                let a = rng.matrix(n, n, scale);
                let e = expm(&a).unwrap();
                let s = expm_series(&a);
                assert!(
                    max_abs_diff(&e, &s) <= 1e-14 * s.amax().max(1.0),
                    "scale {scale} n {n}: {}",
                    max_abs_diff(&e, &s)
                );
            }
        }
    }

    #[test]
    fn expm_closed_forms() {
        // Rotation generator -> rotation by w.
        for &w in &[0.01, 1.0, 3.0, 25.0] {
            let e = expm(&m(2, 2, &[0.0, -w, w, 0.0])).unwrap();
            let r = m(2, 2, &[w.cos(), -w.sin(), w.sin(), w.cos()]);
            assert!(max_abs_diff(&e, &r) < 1e-13 * w.max(1.0), "w = {w}");
        }
        // Nilpotent: e^N = I + N + N^2/2.
        let nil = m(3, 3, &[0.0, 2.0, 3.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0]);
        let exact = m(3, 3, &[1.0, 2.0, 3.0 + 5.0, 0.0, 1.0, 5.0, 0.0, 0.0, 1.0]);
        assert!(max_abs_diff(&expm(&nil).unwrap(), &exact) < 1e-14);
        // Diagonal.
        let diag = DMatrix::from_diagonal(&DVector::from_vec(vec![-3.0, 0.0, 0.7, 12.0]));
        let e = expm(&diag).unwrap();
        for (i, &l) in [-3.0f64, 0.0, 0.7, 12.0].iter().enumerate() {
            assert!((e[(i, i)] - l.exp()).abs() <= 1e-14 * l.exp());
        }
        assert_eq!(e[(0, 1)], 0.0);
        // Repeated eigenvalue (Jordan block): e^{[[l, 1], [0, l]] t} = e^{lt} [[1, t], [0, 1]].
        for &(l, t) in &[(-2.0f64, 1.0f64), (0.5, 3.0), (-1.0, 0.1)] {
            let e = expm(&(m(2, 2, &[l, 1.0, 0.0, l]) * t)).unwrap();
            let exact = m(2, 2, &[1.0, t, 0.0, 1.0]) * (l * t).exp();
            assert!(max_abs_diff(&e, &exact) <= 1e-14 * exact.amax(), "{l} {t}");
        }
        // Empty.
        assert_eq!(expm(&DMatrix::zeros(0, 0)).unwrap().shape(), (0, 0));
        assert!(expm(&DMatrix::zeros(2, 3)).is_err());
        assert!(expm(&m(1, 1, &[f64::NAN])).is_err());
    }

    #[test]
    fn expm_large_norms_use_scaling() {
        // Stiff diagonalizable matrix with a large off-diagonal coupling: [[a, c], [0, b]].
        let (a, b, c) = (-40.0f64, -1.0f64, 300.0f64);
        let e = expm(&m(2, 2, &[a, c, 0.0, b])).unwrap();
        let exact = m(
            2,
            2,
            &[a.exp(), c * (a.exp() - b.exp()) / (a - b), 0.0, b.exp()],
        );
        assert!(max_abs_diff(&e, &exact) <= 1e-13 * exact.amax());
        // Rotation by a large angle: entries stay bounded by 1.
        let w = 200.0f64;
        let e = expm(&m(2, 2, &[0.0, -w, w, 0.0])).unwrap();
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-11 && (e[(1, 0)] - w.sin()).abs() < 1e-11);
        // Similarity: e^{S D S^-1} = S e^D S^-1 with a random S and norm ~ 50.
        let mut rng = Rng(7);
        let s = rng.matrix(4, 4, 1.0) + DMatrix::identity(4, 4) * 3.0;
        let d = DVector::from_vec(vec![-20.0, -5.0, 1.0, 2.5]);
        let sinv = s.clone().try_inverse().unwrap();
        let a = &s * DMatrix::from_diagonal(&d) * &sinv;
        let exact = &s * DMatrix::from_diagonal(&d.map(f64::exp)) * &sinv;
        let e = expm(&a).unwrap();
        assert!(max_abs_diff(&e, &exact) <= 1e-12 * exact.amax());
        // e^A e^-A = I.
        let a = rng.matrix(5, 5, 8.0);
        let prod = expm(&a).unwrap() * expm(&-a).unwrap();
        assert!(max_abs_diff(&prod, &DMatrix::identity(5, 5)) < 1e-8);
    }

    #[test]
    fn logm_inverts_expm() {
        let mut rng = Rng(3);
        for &scale in &[0.01, 0.3, 1.0, 2.0] {
            for n in 1..5 {
                let a = rng.matrix(n, n, scale);
                let l = logm(&expm(&a).unwrap()).unwrap();
                assert!(
                    max_abs_diff(&l, &a) < 1e-12,
                    "scale {scale} n {n}: {}",
                    max_abs_diff(&l, &a)
                );
            }
        }
        // Identity -> 0; a Jordan block.
        assert!(logm(&DMatrix::identity(3, 3)).unwrap().amax() < 1e-15);
        let j = m(2, 2, &[2.0, 1.0, 0.0, 2.0]);
        let exact = m(2, 2, &[2f64.ln(), 0.5, 0.0, 2f64.ln()]);
        assert!(max_abs_diff(&logm(&j).unwrap(), &exact) < 1e-14);
        // Refusals: singular, negative real eigenvalue.
        assert!(logm(&m(2, 2, &[1.0, 0.0, 0.0, 0.0])).is_err());
        assert!(logm(&m(2, 2, &[-1.0, 0.0, 0.0, 2.0])).is_err());
        assert!(logm(&m(2, 2, &[-1.0, 1.0, 0.0, -1.0])).is_err());
        // Complex eigenvalues away from the negative axis are fine (rotation by 2 rad).
        let w = 2.0f64;
        let r = m(2, 2, &[w.cos(), -w.sin(), w.sin(), w.cos()]);
        assert!(max_abs_diff(&logm(&r).unwrap(), &m(2, 2, &[0.0, -w, w, 0.0])) < 1e-14);
    }

    fn sys(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> LinearSystem {
        LinearSystem::new("s", a, b, c, d).unwrap()
    }

    #[test]
    fn zoh_scalar_closed_form() {
        for &(a, b, t) in &[(-2.0f64, 3.0, 0.1), (0.5, -1.0, 2.0), (-50.0, 1.0, 0.3)] {
            let s = sys(
                m(1, 1, &[a]),
                m(1, 1, &[b]),
                m(1, 1, &[1.0]),
                m(1, 1, &[0.0]),
            );
            let d = s.discretize(t).unwrap();
            assert!(d.is_discrete() && d.period() == t);
            let ad = (a * t).exp();
            let bd = ((a * t).exp() - 1.0) / a * b;
            assert!((d.a()[(0, 0)] - ad).abs() <= 1e-15 * ad.max(1.0));
            assert!((d.b()[(0, 0)] - bd).abs() <= 1e-14 * bd.abs());
            assert_eq!(d.num_discrete_states(), 1);
            assert_eq!(d.num_continuous_states(), 0);
            assert_eq!(d.sample_times(), vec![SampleTime::periodic(t)]);
        }
    }

    #[test]
    fn zoh_double_integrator() {
        let s = sys(
            m(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            m(2, 1, &[0.0, 1.0]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.0]),
        );
        let t = 0.25;
        let d = s.discretize(t).unwrap();
        assert!(max_abs_diff(d.a(), &m(2, 2, &[1.0, t, 0.0, 1.0])) < 1e-15);
        assert!(max_abs_diff(d.b(), &m(2, 1, &[t * t / 2.0, t])) < 1e-15);
        assert_eq!(d.c(), s.c());
        // A unit step held for 4 periods moves the position by (4T)^2/2.
        let mut x = vec![0.0, 0.0];
        for _ in 0..4 {
            let mut next = vec![0.0; 2];
            d.update(0.0, &[0], &x, &[1.0], &mut next).unwrap();
            x = next;
        }
        assert!((x[0] - (4.0 * t).powi(2) / 2.0).abs() < 1e-14);
        assert!((x[1] - 4.0 * t).abs() < 1e-14);
        assert!(d.discretize(0.1).is_err());
        assert!(s.discretize(0.0).is_err());
        assert!(s.discretize(f64::NAN).is_err());
    }

    #[test]
    fn discretized_simulation_matches_continuous_at_sample_hits() {
        use crate::{simulate, SimulationOptions};
        // Damped oscillator, zero input: x(kT) = e^{A kT} x0.
        let s = sys(
            m(2, 2, &[0.0, 1.0, -4.0, -0.4]),
            m(2, 1, &[0.0, 1.0]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.0]),
        );
        let t = 0.1;
        let d = s.discretize(t).unwrap();
        let x0 = [1.0, 0.0];
        let opts = SimulationOptions::with_tolerance(1e-10);
        let cont = simulate(&s, (0.0, 2.0), Some(&x0), &opts).unwrap();
        let disc = simulate(&d, (0.0, 2.0), Some(&x0), &opts).unwrap();
        for k in 0..20 {
            let tk = k as f64 * t;
            let exact = expm(&(s.a() * tk)).unwrap() * DVector::from_column_slice(&x0);
            let xc = cont.state.eval(tk);
            let xd = disc.state.eval(tk);
            for i in 0..2 {
                assert!(
                    (xd[i] - exact[i]).abs() < 1e-12,
                    "k {k}: {} {}",
                    xd[i],
                    exact[i]
                );
                assert!(
                    (xc[i] - exact[i]).abs() < 1e-7,
                    "k {k}: {} {}",
                    xc[i],
                    exact[i]
                );
            }
        }
    }

    #[test]
    fn discretize_to_continuous_round_trip() {
        let mut rng = Rng(11);
        for n in 1..5 {
            for mm in 0..3 {
                let a = rng.matrix(n, n, 1.5);
                let b = rng.matrix(n, mm, 1.0);
                let c = rng.matrix(2, n, 1.0);
                let d = rng.matrix(2, mm, 1.0);
                let s = LinearSystem::new("p", a.clone(), b.clone(), c, d).unwrap();
                for &t in &[0.01, 0.1, 0.5] {
                    let back = s.discretize(t).unwrap().to_continuous().unwrap();
                    assert!(!back.is_discrete());
                    assert!(max_abs_diff(back.a(), &a) < 1e-10, "n {n} T {t}");
                    assert!(max_abs_diff(back.b(), &b) < 1e-10, "n {n} T {t}");
                    assert_eq!(back.d(), s.d());
                }
            }
        }
        // Double integrator (singular A, eigenvalue 0 of A maps to 1 of A_d): fine.
        let di = sys(
            m(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            m(2, 1, &[0.0, 1.0]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.0]),
        );
        let back = di.discretize(0.2).unwrap().to_continuous().unwrap();
        assert!(max_abs_diff(back.a(), di.a()) < 1e-12);
        assert!(max_abs_diff(back.b(), di.b()) < 1e-12);
        // Refusals: a continuous system; a discrete one with A_d = -1 or singular A_d.
        assert!(di.to_continuous().is_err());
        let st = SampleTime::periodic(0.1);
        let flip = LinearSystem::discrete(
            "flip",
            m(1, 1, &[-1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[0.0]),
            st,
        )
        .unwrap();
        let err = flip.to_continuous().unwrap_err();
        assert!(err.to_string().contains("negative real axis"), "{err}");
        assert!(err.to_string().contains("flip"));
        let dead = LinearSystem::discrete(
            "dead",
            m(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            m(2, 1, &[0.0, 1.0]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.0]),
            st,
        )
        .unwrap();
        assert!(dead
            .to_continuous()
            .unwrap_err()
            .to_string()
            .contains("singular"));
    }

    #[test]
    fn tustin_matches_trapezoidal_rule() {
        // Scalar: a_d = (1 + aT/2)/(1 - aT/2); with u = 0 the state follows the trapezoidal rule.
        let (a, t) = (-3.0f64, 0.2f64);
        let s = sys(
            m(1, 1, &[a]),
            m(1, 1, &[2.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[0.5]),
        );
        let d = s.discretize_with(t, Discretization::Tustin).unwrap();
        let ad = (1.0 + a * t / 2.0) / (1.0 - a * t / 2.0);
        assert!((d.a()[(0, 0)] - ad).abs() < 1e-15);
        // DC gain preserved: C (I - A_d)^-1 B_d + D_d = -C A^-1 B + D.
        let dc_c = -1.0 / a * 2.0 + 0.5;
        let dc_d = d.b()[(0, 0)] / (1.0 - d.a()[(0, 0)]) + d.d()[(0, 0)];
        assert!((dc_c - dc_d).abs() < 1e-14);
    }

    #[test]
    fn feedthrough_and_jacobians() {
        let s = sys(
            m(2, 2, &[0.0, 1.0, -2.0, -0.3]),
            m(2, 3, &[0.0, 1.0, 0.0, 1.0, 0.0, 2.0]),
            m(2, 2, &[1.0, 0.0, 0.0, 1.0]),
            m(2, 3, &[0.0, 0.0, 4.0, 0.0, 0.0, 0.0]),
        );
        assert!(s.direct_feedthrough());
        assert!(s.feedthrough(0, 2));
        for (o, i) in [(0, 0), (0, 1), (1, 0), (1, 1), (1, 2), (5, 5)] {
            assert!(!s.feedthrough(o, i));
        }
        let no_d = sys(
            m(1, 1, &[1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[0.0]),
        );
        assert!(!no_d.direct_feedthrough() && !no_d.feedthrough(0, 0));
        assert!(s.time_invariant() && s.is_smooth());
        // Jacobians against finite differences of dynamics and output.
        let x = [0.3, -1.2];
        let u = [0.5, 2.0, -1.0];
        let mut fx = vec![0.0; 4];
        let mut fu = vec![0.0; 6];
        assert!(s.dynamics_jacobian(0.0, &x, &u, &mut fx, &mut fu).unwrap());
        let (jx, ju) = fd_jacobian(2, &x, &u, |x, u, out| s.dynamics(0.0, x, u, out)).unwrap();
        assert!(max_abs_diff(&DMatrix::from_column_slice(2, 2, &fx), &jx) < 1e-7);
        assert!(max_abs_diff(&DMatrix::from_column_slice(2, 3, &fu), &ju) < 1e-7);
        let mut gx = vec![0.0; 4];
        let mut gu = vec![0.0; 6];
        assert!(s.output_jacobian(0.0, &x, &u, &mut gx, &mut gu).unwrap());
        let (jx, ju) = fd_jacobian(2, &x, &u, |x, u, out| s.output(0.0, x, u, out)).unwrap();
        assert!(max_abs_diff(&DMatrix::from_column_slice(2, 2, &gx), &jx) < 1e-7);
        assert!(max_abs_diff(&DMatrix::from_column_slice(2, 3, &gu), &ju) < 1e-7);
        // Values.
        let mut xdot = [f64::NAN; 2];
        s.dynamics(0.0, &x, &u, &mut xdot).unwrap();
        assert_eq!(xdot, [-1.2 + 2.0, -2.0 * 0.3 + 0.3 * 1.2 + 0.5 - 2.0]);
        let mut y = [f64::NAN; 2];
        s.output(0.0, &x, &u, &mut y).unwrap();
        assert_eq!(y, [0.3 - 4.0, -1.2]);
    }

    #[test]
    fn constructors_check_shapes_and_frames() {
        assert!(LinearSystem::new(
            "bad",
            m(2, 2, &[0.0; 4]),
            m(1, 1, &[0.0]),
            m(1, 2, &[0.0; 2]),
            m(1, 1, &[0.0])
        )
        .unwrap_err()
        .to_string()
        .contains("B"));
        assert!(LinearSystem::new(
            "bad",
            m(1, 1, &[f64::INFINITY]),
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0])
        )
        .is_err());
        let st = SampleTime::new(0.1, 0.2);
        assert!(LinearSystem::discrete(
            "bad",
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0]),
            st
        )
        .is_err());
        let g = LinearSystem::gain("k", m(1, 2, &[1.0, 2.0])).unwrap();
        assert_eq!((g.num_states(), g.num_inputs(), g.num_outputs()), (0, 2, 1));
        let s = g
            .clone()
            .with_frames(
                Frame::indexed("in", "v", 2),
                Frame::empty(),
                Frame::indexed("out", "w", 1),
            )
            .unwrap();
        assert_eq!(s.input_frame().coordinates(), &["v[0]", "v[1]"]);
        assert!(g
            .with_frames(Frame::indexed("in", "v", 3), Frame::empty(), Frame::empty())
            .is_err());
    }

    fn random_system(rng: &mut Rng, n: usize, m_: usize, p: usize, name: &str) -> LinearSystem {
        LinearSystem::new(
            name,
            rng.matrix(n, n, 1.0),
            rng.matrix(n, m_, 1.0),
            rng.matrix(p, n, 1.0),
            rng.matrix(p, m_, 0.5),
        )
        .unwrap()
    }

    /// Evaluates two systems connected by hand (cascade) and compares with the combination.
    #[test]
    fn cascade_matches_hand_connection() {
        let mut rng = Rng(5);
        let a = random_system(&mut rng, 2, 1, 2, "a");
        let b = random_system(&mut rng, 3, 2, 1, "b");
        let c = LinearSystem::cascade(&a, &b).unwrap();
        assert_eq!(c.name(), "a_cascade_b");
        assert_eq!((c.order(), c.num_inputs(), c.num_outputs()), (5, 1, 1));
        // Hand-computed matrices.
        assert!(max_abs_diff(&c.a().view((2, 0), (3, 2)).into_owned(), &(b.b() * a.c())) == 0.0);
        assert!(max_abs_diff(c.d(), &(b.d() * a.d())) == 0.0);
        assert_eq!(c.a().view((0, 2), (2, 3)).amax(), 0.0);
        for _ in 0..5 {
            let x: Vec<f64> = (0..5).map(|_| rng.next()).collect();
            let u = [rng.next()];
            let (mut ya, mut xa, mut xb, mut yb) = ([0.0; 2], [0.0; 2], [0.0; 3], [0.0; 1]);
            a.output(0.0, &x[..2], &u, &mut ya).unwrap();
            a.dynamics(0.0, &x[..2], &u, &mut xa).unwrap();
            b.dynamics(0.0, &x[2..], &ya, &mut xb).unwrap();
            b.output(0.0, &x[2..], &ya, &mut yb).unwrap();
            let mut xc = [0.0; 5];
            let mut yc = [0.0; 1];
            c.dynamics(0.0, &x, &u, &mut xc).unwrap();
            c.output(0.0, &x, &u, &mut yc).unwrap();
            let hand: Vec<f64> = xa.iter().chain(&xb).copied().collect();
            for (h, v) in hand.iter().zip(&xc) {
                assert!((h - v).abs() < 1e-14);
            }
            assert!((yc[0] - yb[0]).abs() < 1e-14);
        }
        assert_eq!(
            c.state_frame().coordinates(),
            &["a.x[0]", "a.x[1]", "b.x[0]", "b.x[1]", "b.x[2]"]
        );
        // Mismatched sizes name both systems.
        let err = LinearSystem::cascade(&b, &b).unwrap_err();
        assert!(
            matches!(err, Error::FrameMismatch { ref from_system, ref to_system, .. }
            if from_system == "b" && to_system == "b")
        );
        let err = LinearSystem::cascade(&a, &a.clone().with_name("a2")).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("a2") && msg.contains("connecting a to"),
            "{msg}"
        );
        // b (1 output) into a (1 input) is fine.
        assert_eq!(LinearSystem::cascade(&b, &a).unwrap().order(), 5);
        // Continuous into discrete is refused; a discrete pair with equal periods is fine.
        let bd = b.discretize(0.1).unwrap();
        assert!(LinearSystem::cascade(&a, &bd).is_err());
        let ad = a.discretize(0.1).unwrap();
        let cd = LinearSystem::cascade(&ad, &bd).unwrap();
        assert_eq!(cd.sample_time(), Some(SampleTime::periodic(0.1)));
        assert!(LinearSystem::cascade(&ad, &b.discretize(0.2).unwrap()).is_err());
        // A static gain combines with a discrete system.
        let k = LinearSystem::gain("k", m(1, 1, &[2.0])).unwrap();
        assert!(LinearSystem::cascade(&k, &ad).unwrap().is_discrete());
    }

    #[test]
    fn feedback_matches_hand_connection() {
        let mut rng = Rng(9);
        // Both with direct feedthrough: the loop is solved.
        let a = random_system(&mut rng, 2, 2, 1, "plant");
        let b = random_system(&mut rng, 1, 1, 2, "ctrl");
        let f = LinearSystem::feedback(&a, &b).unwrap();
        assert_eq!(f.name(), "plant_feedback_ctrl");
        assert_eq!((f.order(), f.num_inputs(), f.num_outputs()), (3, 2, 1));
        for _ in 0..5 {
            let x: Vec<f64> = (0..3).map(|_| rng.next()).collect();
            let u = [rng.next(), rng.next()];
            // Solve the loop by hand: u1 = u + y2, y1 = C1 x1 + D1 u1, y2 = C2 x2 + D2 y1.
            let (x1, x2) = (
                DVector::from_column_slice(&x[..2]),
                DVector::from_column_slice(&x[2..]),
            );
            let uu = DVector::from_column_slice(&u);
            let lhs = DMatrix::identity(2, 2) - b.d() * a.d();
            let rhs = &uu + b.c() * &x2 + b.d() * a.c() * &x1;
            let u1 = lhs.lu().solve(&rhs).unwrap();
            let y1 = a.c() * &x1 + a.d() * &u1;
            let y2 = b.c() * &x2 + b.d() * &y1;
            assert!(((&uu + &y2) - &u1).amax() < 1e-14);
            let (mut xa, mut xb) = ([0.0; 2], [0.0; 1]);
            a.dynamics(0.0, &x[..2], u1.as_slice(), &mut xa).unwrap();
            b.dynamics(0.0, &x[2..], y1.as_slice(), &mut xb).unwrap();
            let mut xf = [0.0; 3];
            let mut yf = [0.0; 1];
            f.dynamics(0.0, &x, &u, &mut xf).unwrap();
            f.output(0.0, &x, &u, &mut yf).unwrap();
            for (h, v) in xa.iter().chain(&xb).zip(&xf) {
                assert!((h - v).abs() < 1e-13, "{h} {v}");
            }
            assert!((yf[0] - y1[0]).abs() < 1e-13);
        }
        // Hand-computed matrices when D_a = 0 (Drake MATLAB's formulas).
        let a0 = LinearSystem::new(
            "p",
            m(1, 1, &[-1.0]),
            m(1, 1, &[2.0]),
            m(1, 1, &[3.0]),
            m(1, 1, &[0.0]),
        )
        .unwrap();
        let k = LinearSystem::gain("k", m(1, 1, &[-0.5])).unwrap();
        let f = LinearSystem::feedback(&a0, &k).unwrap();
        // xdot = -x + 2 (u - 0.5 * 3 x) = -4 x + 2 u.
        assert_eq!(f.a()[(0, 0)], -4.0);
        assert_eq!(f.b()[(0, 0)], 2.0);
        assert_eq!(f.c()[(0, 0)], 3.0);
        assert_eq!(f.d()[(0, 0)], 0.0);
        // Algebraic loop I - D1 D2 = 0.
        let one = LinearSystem::gain("one", m(1, 1, &[1.0])).unwrap();
        let two = LinearSystem::gain("two", m(1, 1, &[1.0])).unwrap();
        let err = LinearSystem::feedback(&one, &two).unwrap_err();
        assert_eq!(
            err,
            Error::AlgebraicLoop {
                systems: vec!["one".into(), "two".into()]
            }
        );
        // Size mismatch names both.
        assert!(matches!(
            LinearSystem::feedback(&a, &a).unwrap_err(),
            Error::FrameMismatch { .. }
        ));
        // Different sample times refused.
        let ad = a.discretize(0.1).unwrap();
        assert!(LinearSystem::feedback(&ad, &b).is_err());
    }

    #[test]
    fn parallel_is_block_diagonal() {
        let mut rng = Rng(13);
        let a = random_system(&mut rng, 2, 1, 1, "a");
        let b = random_system(&mut rng, 1, 2, 2, "b");
        let p = LinearSystem::parallel(&a, &b).unwrap();
        assert_eq!((p.order(), p.num_inputs(), p.num_outputs()), (3, 3, 3));
        assert_eq!(p.d()[(0, 1)], 0.0);
        assert_eq!(p.d()[(1, 1)], b.d()[(0, 0)]);
        assert_eq!(p.input_frame().coordinates(), &["a.u", "b.u[0]", "b.u[1]"]);
        let same = LinearSystem::parallel(&a, &a).unwrap();
        assert_eq!(same.state_frame().coordinates()[2], "a_2.x[0]");
    }

    /// xdot = -x + x^3 + u, y = x^2 (smooth, user jacobian not provided).
    struct Cubic;
    impl System for Cubic {
        fn name(&self) -> &str {
            "cubic"
        }
        fn num_continuous_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            1
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = -x[0] + x[0].powi(3) + u[0];
            Ok(())
        }
        fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0] * x[0];
            Ok(())
        }
    }

    #[test]
    fn linearize_by_differences_and_by_jacobians() {
        // Equilibrium x = 0.5, u = 0.5 - 0.125 = 0.375.
        let l = linearize(&Cubic, 0.0, &[0.5], &[0.375]).unwrap();
        assert!((l.a()[(0, 0)] - (-1.0 + 3.0 * 0.25)).abs() < 1e-7);
        assert!((l.b()[(0, 0)] - 1.0).abs() < 1e-7);
        assert!((l.c()[(0, 0)] - 1.0).abs() < 1e-7);
        assert!(l.d()[(0, 0)].abs() < 1e-7);
        assert_eq!(l.name(), "cubic_linearized");
        // Not an equilibrium.
        assert!(linearize(&Cubic, 0.0, &[0.5], &[0.0]).is_err());
        assert!(linearize_with_tolerance(&Cubic, 0.0, &[0.5], &[0.0], f64::INFINITY).is_ok());
        assert!(linearize(&Cubic, 0.0, &[0.5, 1.0], &[0.0]).is_err());
        // A linear system linearizes to itself, exactly (user jacobians).
        let mut rng = Rng(17);
        let s = random_system(&mut rng, 3, 2, 2, "s");
        let l = linearize(&s, 0.0, &[0.0; 3], &[0.0; 2]).unwrap();
        assert_eq!(l.a(), s.a());
        assert_eq!(l.d(), s.d());
        // A discrete linear system, by differences of the update.
        let sd = s.discretize(0.1).unwrap();
        let l = linearize(&sd, 0.0, &[0.0; 3], &[0.0; 2]).unwrap();
        assert!(l.is_discrete());
        assert!(max_abs_diff(l.a(), sd.a()) < 1e-8);
        assert!(max_abs_diff(l.b(), sd.b()) < 1e-8);
    }

    struct Kink;
    impl System for Kink {
        fn name(&self) -> &str {
            "kink"
        }
        fn num_continuous_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            0
        }
        fn is_smooth(&self) -> bool {
            false
        }
        fn dynamics(&self, _t: f64, x: &[f64], _u: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = -x[0].abs();
            Ok(())
        }
        fn output(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) -> Result<()> {
            Ok(())
        }
    }

    #[test]
    fn linearize_refuses_non_smooth() {
        assert!(matches!(
            linearize(&Kink, 0.0, &[0.0], &[]).unwrap_err(),
            Error::Unsupported { .. }
        ));
    }
}
