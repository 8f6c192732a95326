//! Affine systems: a [`LinearSystem`] plus constant offsets.
//!
//! Drake's `AffineSystem`: continuous,
//!
//! ```text
//! xdot = A x + B u + f0,    y = C x + D u + y0,
//! ```
//!
//! or discrete with one sample time, `x[n+1] = A x[n] + B u[n] + f0`. A [`LinearSystem`]
//! converts into an affine system with zero offsets ([`From`]); an affine system with zero
//! offsets converts back ([`AffineSystem::to_linear`]). [`first_order_taylor_approximation`]
//! is Drake's `FirstOrderTaylorApproximation`: the affine model of any smooth system about any
//! point, in the system's own coordinates.

use nalgebra::{DMatrix, DVector};

use super::lti::{first_order, LinearSystem};
use crate::error::{Error, Result};
use crate::framework::{Frame, SampleTime, System};
use crate::linalg::{expm, mul_acc};

/// A continuous or discrete affine system. See the [module docs](self).
///
/// Invariants: those of [`LinearSystem`] for `(A, B, C, D)`; `f0` has `n` and `y0` has `p`
/// finite entries.
#[derive(Clone, Debug)]
pub struct AffineSystem {
    linear: LinearSystem,
    f0: DVector<f64>,
    y0: DVector<f64>,
}

impl From<LinearSystem> for AffineSystem {
    /// The linear system with zero offsets (same name, frames, sample time).
    fn from(linear: LinearSystem) -> Self {
        let n = linear.order();
        let p = linear.c().nrows();
        AffineSystem {
            linear,
            f0: DVector::zeros(n),
            y0: DVector::zeros(p),
        }
    }
}

impl AffineSystem {
    /// A continuous-time affine system `xdot = A x + B u + f0`, `y = C x + D u + y0`.
    ///
    /// Errors ([`Error::InvalidArgument`]) as [`LinearSystem::new`], and when `f0` does not
    /// have `n` entries or `y0` `p` entries, or an offset is not finite.
    pub fn new(
        name: impl Into<String>,
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        f0: DVector<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        y0: DVector<f64>,
    ) -> Result<Self> {
        Self::from_linear(LinearSystem::new(name, a, b, c, d)?, f0, y0)
    }

    /// A discrete-time affine system `x[n+1] = A x[n] + B u[n] + f0`, `y = C x + D u + y0`,
    /// updating at the hits of `sample_time`. Errors as [`new`](Self::new) and
    /// [`LinearSystem::discrete`].
    #[allow(clippy::too_many_arguments)]
    pub fn discrete(
        name: impl Into<String>,
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        f0: DVector<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        y0: DVector<f64>,
        sample_time: SampleTime,
    ) -> Result<Self> {
        Self::from_linear(
            LinearSystem::discrete(name, a, b, c, d, sample_time)?,
            f0,
            y0,
        )
    }

    /// The affine system with linear part `linear` (its name, frames, sample time and initial
    /// state) and offsets `f0` (`n` entries), `y0` (`p` entries). Errors on wrong lengths or
    /// non-finite offsets.
    pub fn from_linear(linear: LinearSystem, f0: DVector<f64>, y0: DVector<f64>) -> Result<Self> {
        for (what, v, n) in [("f0", &f0, linear.order()), ("y0", &y0, linear.c().nrows())] {
            if v.len() != n {
                return Err(Error::WrongSize {
                    system: linear.name().to_string(),
                    what: what.to_string(),
                    expected: n,
                    got: v.len(),
                });
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(Error::invalid(
                    linear.name(),
                    format!("{what} is not finite"),
                ));
            }
        }
        Ok(AffineSystem { linear, f0, y0 })
    }

    /// The same system with explicit frames (see [`LinearSystem::with_frames`]).
    pub fn with_frames(mut self, input: Frame, state: Frame, output: Frame) -> Result<Self> {
        self.linear = self.linear.with_frames(input, state, output)?;
        Ok(self)
    }
    /// The same system under another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.linear = self.linear.with_name(name);
        self
    }
    /// The same system with a default initial state (see
    /// [`LinearSystem::with_initial_state`]).
    pub fn with_initial_state(mut self, x0: &[f64]) -> Result<Self> {
        self.linear = self.linear.with_initial_state(x0)?;
        Ok(self)
    }

    /// The linear part `(A, B, C, D)` as a [`LinearSystem`] (offsets dropped).
    pub fn linear_part(&self) -> &LinearSystem {
        &self.linear
    }
    /// `A` (`n x n`).
    pub fn a(&self) -> &DMatrix<f64> {
        self.linear.a()
    }
    /// `B` (`n x m`).
    pub fn b(&self) -> &DMatrix<f64> {
        self.linear.b()
    }
    /// `C` (`p x n`).
    pub fn c(&self) -> &DMatrix<f64> {
        self.linear.c()
    }
    /// `D` (`p x m`).
    pub fn d(&self) -> &DMatrix<f64> {
        self.linear.d()
    }
    /// The state offset `f0` (`n` entries).
    pub fn f0(&self) -> &DVector<f64> {
        &self.f0
    }
    /// The output offset `y0` (`p` entries).
    pub fn y0(&self) -> &DVector<f64> {
        &self.y0
    }
    /// Whether the system is discrete-time.
    pub fn is_discrete(&self) -> bool {
        self.linear.is_discrete()
    }
    /// The sample period, `0.0` for a continuous-time system.
    pub fn period(&self) -> f64 {
        self.linear.period()
    }
    /// The sample time, `None` for a continuous-time system.
    pub fn sample_time(&self) -> Option<SampleTime> {
        self.linear.sample_time()
    }

    /// The linear system, when both offsets are exactly zero; else [`Error::InvalidArgument`].
    pub fn to_linear(&self) -> Result<LinearSystem> {
        if self.f0.iter().chain(self.y0.iter()).any(|&v| v != 0.0) {
            return Err(Error::invalid(
                self.linear.name(),
                "to_linear: the affine offsets f0, y0 are not zero",
            ));
        }
        Ok(self.linear.clone())
    }

    /// The exact zero-order-hold discretization with the given period (offset 0): `A_d`,
    /// `B_d` as [`LinearSystem::discretize`] and `f0_d = int_0^T e^{A s} ds f0`, all from
    /// `expm([[A, B, f0], [0, 0, 0], [0, 0, 0]] T)`. Errors when the system is discrete or the
    /// period is not finite and positive.
    pub fn discretize(&self, period: f64) -> Result<Self> {
        let lin = self.linear.discretize(period)?;
        let n = self.linear.order();
        let mut block = DMatrix::zeros(n + 1, n + 1);
        block
            .view_mut((0, 0), (n, n))
            .copy_from(&(self.linear.a() * period));
        block
            .view_mut((0, n), (n, 1))
            .copy_from(&(&self.f0 * period));
        let e = expm(&block)?;
        let f0 = e.view((0, n), (n, 1)).column(0).into_owned();
        Self::from_linear(lin, f0, self.y0.clone())
    }
}

impl AffineSystem {
    /// The cascade combination (`a`'s output drives `b`'s input), staying affine: the linear
    /// part is [`LinearSystem::cascade`] and the offsets are `f0 = [f0_a; B_b y0_a + f0_b]`,
    /// `y0 = D_b y0_a + y0_b` (Drake MATLAB's `AffineSystem.cascade`). Errors as
    /// [`LinearSystem::cascade`].
    pub fn cascade(a: &AffineSystem, b: &AffineSystem) -> Result<AffineSystem> {
        let lin = LinearSystem::cascade(&a.linear, &b.linear)?;
        let f0b = b.linear.b() * &a.y0 + &b.f0;
        let f0 = DVector::from_iterator(
            a.f0.len() + f0b.len(),
            a.f0.iter().chain(f0b.iter()).copied(),
        );
        let y0 = b.linear.d() * &a.y0 + &b.y0;
        Self::from_linear(lin, f0, y0)
    }

    /// The feedback combination with Drake MATLAB's positive convention (`u_a = u + y_b`,
    /// `u_b = y_a`, output `y_a`; see [`LinearSystem::feedback`]), staying affine. With
    /// `E = (I - D_b D_a)^-1`, the constant parts of the loop signals are
    /// `ubar_a = E (D_b y0_a + y0_b)` and `ybar_a = y0_a + D_a ubar_a`, and the offsets are
    /// `f0 = [f0_a + B_a ubar_a; f0_b + B_b ybar_a]`, `y0 = ybar_a` (Drake's
    /// `AffineSystem.feedback` when `D_a = 0` or `D_b = 0`). Errors as
    /// [`LinearSystem::feedback`].
    pub fn feedback(a: &AffineSystem, b: &AffineSystem) -> Result<AffineSystem> {
        let lin = LinearSystem::feedback(&a.linear, &b.linear)?;
        let m = a.linear.num_inputs();
        let loop_matrix = DMatrix::identity(m, m) - b.linear.d() * a.linear.d();
        let e = loop_matrix
            .try_inverse()
            .ok_or_else(|| Error::AlgebraicLoop {
                systems: vec![a.name().to_string(), b.name().to_string()],
            })?;
        let ubar = &e * (b.linear.d() * &a.y0 + &b.y0);
        let ybar = &a.y0 + a.linear.d() * &ubar;
        let f0a = &a.f0 + a.linear.b() * &ubar;
        let f0b = &b.f0 + b.linear.b() * &ybar;
        let f0 =
            DVector::from_iterator(f0a.len() + f0b.len(), f0a.iter().chain(f0b.iter()).copied());
        Self::from_linear(lin, f0, ybar)
    }

    /// The parallel combination (inputs and outputs stacked, see
    /// [`LinearSystem::parallel`]), offsets stacked. Errors as [`LinearSystem::parallel`].
    pub fn parallel(a: &AffineSystem, b: &AffineSystem) -> Result<AffineSystem> {
        let lin = LinearSystem::parallel(&a.linear, &b.linear)?;
        let stack = |x: &DVector<f64>, y: &DVector<f64>| {
            DVector::from_iterator(x.len() + y.len(), x.iter().chain(y.iter()).copied())
        };
        Self::from_linear(lin, stack(&a.f0, &b.f0), stack(&a.y0, &b.y0))
    }
}

impl System for AffineSystem {
    fn name(&self) -> &str {
        self.linear.name()
    }
    fn kind(&self) -> crate::framework::SystemKind {
        crate::framework::SystemKind {
            structure: crate::framework::Structure::Affine,
            ..crate::framework::SystemKind::GENERAL
        }
    }
    fn structured(&self, form: std::any::TypeId) -> Option<&dyn std::any::Any> {
        crate::framework::structured_self(self, form)
    }
    fn num_continuous_states(&self) -> usize {
        self.linear.num_continuous_states()
    }
    fn num_discrete_states(&self) -> usize {
        self.linear.num_discrete_states()
    }
    fn num_inputs(&self) -> usize {
        self.linear.num_inputs()
    }
    fn num_outputs(&self) -> usize {
        self.linear.num_outputs()
    }
    /// `D != 0`.
    fn direct_feedthrough(&self) -> bool {
        self.linear.direct_feedthrough()
    }
    /// `D[output, input] != 0`.
    fn feedthrough(&self, output: usize, input: usize) -> bool {
        self.linear.feedthrough(output, input)
    }
    fn time_invariant(&self) -> bool {
        true
    }
    fn is_smooth(&self) -> bool {
        true
    }
    fn sample_times(&self) -> Vec<SampleTime> {
        self.linear.sample_times()
    }
    fn input_frame(&self) -> Frame {
        self.linear.input_frame()
    }
    fn state_frame(&self) -> Frame {
        self.linear.state_frame()
    }
    fn output_frame(&self) -> Frame {
        self.linear.output_frame()
    }
    fn initial_state(&self, t0: f64, u: &[f64], x: &mut [f64]) {
        self.linear.initial_state(t0, u, x)
    }
    /// `xdot = A x + B u + f0` (nothing for a discrete system).
    #[inline]
    fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xcdot: &mut [f64]) -> Result<()> {
        if !self.is_discrete() {
            xcdot.copy_from_slice(self.f0.as_slice());
            mul_acc(self.linear.a(), x, xcdot);
            mul_acc(self.linear.b(), u, xcdot);
        }
        Ok(())
    }
    /// `x_d+ = A x + B u + f0` (nothing for a continuous system).
    fn update(
        &self,
        _t: f64,
        _hits: &[usize],
        x: &[f64],
        u: &[f64],
        xd_next: &mut [f64],
    ) -> Result<()> {
        if self.is_discrete() {
            xd_next.copy_from_slice(self.f0.as_slice());
            mul_acc(self.linear.a(), x, xd_next);
            mul_acc(self.linear.b(), u, xd_next);
        }
        Ok(())
    }
    /// `y = C x + D u + y0`.
    #[inline]
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) -> Result<()> {
        y.copy_from_slice(self.y0.as_slice());
        mul_acc(self.linear.c(), x, y);
        mul_acc(self.linear.d(), u, y);
        Ok(())
    }
    /// Exact: `A`, `B` (nothing to write for a discrete system).
    fn dynamics_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<bool> {
        self.linear.dynamics_jacobian(t, x, u, dfdx, dfdu)
    }
    /// Exact: `C`, `D`.
    fn output_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dgdx: &mut [f64],
        dgdu: &mut [f64],
    ) -> Result<bool> {
        self.linear.output_jacobian(t, x, u, dgdx, dgdu)
    }
}

/// Drake's `FirstOrderTaylorApproximation`: the affine system that agrees with `system` to
/// first order about `(t0, x0, u0)`, which need not be an equilibrium, in the system's own
/// coordinates (same frames; name `"{name}_taylor1"`):
///
/// ```text
/// xdot = A x + B u + f0,   f0 = f(t0, x0, u0) - A x0 - B u0,
/// y    = C x + D u + y0,   y0 = g(t0, x0, u0) - C x0 - D u0,
/// ```
///
/// with `A, B, C, D` the Jacobians at the point (the system's own when provided, else central
/// differences, as in [`linearize`](super::lti::linearize)). A discrete system is
/// approximated through its update, giving a discrete affine system with its sample time.
///
/// Errors as [`linearize`](super::lti::linearize), without the equilibrium requirement.
pub fn first_order_taylor_approximation<S: System + ?Sized>(
    system: &S,
    t0: f64,
    x0: &[f64],
    u0: &[f64],
) -> Result<AffineSystem> {
    let fo = first_order(system, "first_order_taylor_approximation", t0, x0, u0)?;
    let xv = DVector::from_column_slice(x0);
    let uv = DVector::from_column_slice(u0);
    let f0 = &fo.f0 - &fo.a * &xv - &fo.b * &uv;
    let y0 = &fo.y0 - &fo.c * &xv - &fo.d * &uv;
    let name = format!("{}_taylor1", system.name());
    let lin = match fo.sample_time {
        Some(st) => LinearSystem::discrete(name, fo.a, fo.b, fo.c, fo.d, st)?,
        None => LinearSystem::new(name, fo.a, fo.b, fo.c, fo.d)?,
    };
    let lin = lin.with_frames(
        system.input_frame(),
        system.state_frame(),
        system.output_frame(),
    )?;
    AffineSystem::from_linear(lin, f0, y0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, data)
    }
    fn v(data: &[f64]) -> DVector<f64> {
        DVector::from_column_slice(data)
    }

    fn example() -> AffineSystem {
        AffineSystem::new(
            "aff",
            m(2, 2, &[0.0, 1.0, -2.0, -0.5]),
            m(2, 1, &[0.0, 1.0]),
            v(&[0.5, -1.0]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.25]),
            v(&[3.0]),
        )
        .unwrap()
    }

    #[test]
    fn evaluates_with_offsets() {
        let s = example();
        let mut xdot = [0.0; 2];
        s.dynamics(0.0, &[1.0, 2.0], &[4.0], &mut xdot).unwrap();
        assert_eq!(xdot, [2.0 + 0.5, -2.0 - 1.0 + 4.0 - 1.0]);
        let mut y = [0.0];
        s.output(0.0, &[1.0, 2.0], &[4.0], &mut y).unwrap();
        assert_eq!(y, [1.0 + 1.0 + 3.0]);
        assert!(s.direct_feedthrough() && s.feedthrough(0, 0));
        assert!(s.to_linear().is_err());
        let mut fx = [0.0; 4];
        let mut fu = [0.0; 2];
        assert!(s
            .dynamics_jacobian(0.0, &[0.0; 2], &[0.0], &mut fx, &mut fu)
            .unwrap());
        assert_eq!(fx, [0.0, -2.0, 1.0, -0.5]);
        // Wrong offset sizes.
        assert!(AffineSystem::new(
            "bad",
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0]),
            v(&[0.0, 1.0]),
            m(1, 1, &[0.0]),
            m(1, 1, &[0.0]),
            v(&[0.0])
        )
        .is_err());
    }

    #[test]
    fn from_linear_and_back() {
        let lin = example().linear_part().clone();
        let aff: AffineSystem = lin.clone().into();
        assert_eq!(aff.f0().amax(), 0.0);
        let back = aff.to_linear().unwrap();
        assert_eq!(back.a(), lin.a());
        let mut y1 = [0.0];
        let mut y2 = [0.0];
        lin.output(0.0, &[0.3, 0.1], &[2.0], &mut y1).unwrap();
        aff.output(0.0, &[0.3, 0.1], &[2.0], &mut y2).unwrap();
        assert_eq!(y1, y2);
    }

    #[test]
    fn discretize_scalar_closed_form() {
        // xdot = a x + f0: x(T) = e^{aT} x0 + (e^{aT} - 1)/a f0.
        let (a, f0, t) = (-1.5f64, 2.0f64, 0.4f64);
        let s = AffineSystem::new(
            "s",
            m(1, 1, &[a]),
            m(1, 0, &[]),
            v(&[f0]),
            m(1, 1, &[1.0]),
            m(1, 0, &[]),
            v(&[0.0]),
        )
        .unwrap();
        let d = s.discretize(t).unwrap();
        assert!(d.is_discrete());
        assert!((d.a()[(0, 0)] - (a * t).exp()).abs() < 1e-15);
        assert!((d.f0()[0] - ((a * t).exp() - 1.0) / a * f0).abs() < 1e-15);
        let mut next = [0.0];
        d.update(0.0, &[0], &[1.0], &[], &mut next).unwrap();
        let exact = (a * t).exp() + ((a * t).exp() - 1.0) / a * f0;
        assert!((next[0] - exact).abs() < 1e-15);
    }

    fn random_affine(seed: u64, name: &str, n: usize, mi: usize, p: usize) -> AffineSystem {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut mat = |r: usize, c: usize| DMatrix::from_fn(r, c, |_, _| next());
        let (a, b, c, d) = (mat(n, n), mat(n, mi), mat(p, n), mat(p, mi) * 0.5);
        let (f0, y0) = (
            mat(n, 1).column(0).into_owned(),
            mat(p, 1).column(0).into_owned(),
        );
        AffineSystem::new(name, a, b, f0, c, d, y0).unwrap()
    }

    #[test]
    fn combinations_match_hand_connection() {
        let a = random_affine(1, "a", 2, 1, 2);
        let b = random_affine(2, "b", 1, 2, 1);
        let c = AffineSystem::cascade(&a, &b).unwrap();
        let f = AffineSystem::feedback(&a, &b).unwrap();
        let x = [0.3, -0.6, 0.8];
        let u = [0.7];
        // Cascade by hand.
        let (mut ya, mut xa, mut xb, mut yb) = ([0.0; 2], [0.0; 2], [0.0; 1], [0.0; 1]);
        a.output(0.0, &x[..2], &u, &mut ya).unwrap();
        a.dynamics(0.0, &x[..2], &u, &mut xa).unwrap();
        b.dynamics(0.0, &x[2..], &ya, &mut xb).unwrap();
        b.output(0.0, &x[2..], &ya, &mut yb).unwrap();
        let (mut xc, mut yc) = ([0.0; 3], [0.0; 1]);
        c.dynamics(0.0, &x, &u, &mut xc).unwrap();
        c.output(0.0, &x, &u, &mut yc).unwrap();
        for (h, v) in xa.iter().chain(&xb).zip(&xc) {
            assert!((h - v).abs() < 1e-14);
        }
        assert!((yb[0] - yc[0]).abs() < 1e-14);
        // Feedback by hand: solve u1 = u + y2(y1(u1)) by fixed point on the affine map.
        let da = a.d();
        let db = b.d();
        let x1 = DVector::from_column_slice(&x[..2]);
        let x2 = DVector::from_column_slice(&x[2..]);
        let lhs = DMatrix::identity(1, 1) - db * da;
        let rhs =
            DVector::from_column_slice(&u) + b.c() * &x2 + db * (a.c() * &x1 + a.y0()) + b.y0();
        let u1 = lhs.lu().solve(&rhs).unwrap();
        a.output(0.0, &x[..2], u1.as_slice(), &mut ya).unwrap();
        a.dynamics(0.0, &x[..2], u1.as_slice(), &mut xa).unwrap();
        b.dynamics(0.0, &x[2..], &ya, &mut xb).unwrap();
        let (mut xf, mut yf) = ([0.0; 3], [0.0; 2]);
        f.dynamics(0.0, &x, &u, &mut xf).unwrap();
        f.output(0.0, &x, &u, &mut yf).unwrap();
        for (h, v) in xa.iter().chain(&xb).zip(&xf) {
            assert!((h - v).abs() < 1e-13, "{h} {v}");
        }
        for (h, v) in ya.iter().zip(&yf) {
            assert!((h - v).abs() < 1e-13);
        }
        // Parallel stacks the offsets.
        let p = AffineSystem::parallel(&a, &b).unwrap();
        assert_eq!(p.f0()[2], b.f0()[0]);
        assert_eq!(p.y0()[2], b.y0()[0]);
    }

    /// Pendulum-like: xdot = [x1, -sin(x0) + u], y = cos(x0).
    struct Pendulum;
    impl System for Pendulum {
        fn name(&self) -> &str {
            "pend"
        }
        fn num_continuous_states(&self) -> usize {
            2
        }
        fn num_inputs(&self) -> usize {
            1
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn direct_feedthrough(&self) -> bool {
            false
        }
        fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = x[1];
            xdot[1] = -x[0].sin() + u[0];
            Ok(())
        }
        fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0].cos();
            Ok(())
        }
    }

    #[test]
    fn taylor_approximation_at_a_non_equilibrium() {
        let (x0, u0) = ([0.7, 0.2], [0.1]);
        let aff = first_order_taylor_approximation(&Pendulum, 0.0, &x0, &u0).unwrap();
        assert_eq!(aff.name(), "pend_taylor1");
        // Exact at the point.
        let mut f = [0.0; 2];
        let mut fa = [0.0; 2];
        Pendulum.dynamics(0.0, &x0, &u0, &mut f).unwrap();
        aff.dynamics(0.0, &x0, &u0, &mut fa).unwrap();
        assert!((f[0] - fa[0]).abs() < 1e-12 && (f[1] - fa[1]).abs() < 1e-9);
        // Jacobian: [[0, 1], [-cos(x0), 0]], B = [0; 1], C = [-sin(x0), 0].
        assert!((aff.a()[(1, 0)] + 0.7f64.cos()).abs() < 1e-7);
        assert!((aff.c()[(0, 0)] + 0.7f64.sin()).abs() < 1e-7);
        // Second-order accurate nearby: error ~ |dx|^2.
        let dx = 1e-3;
        let x = [x0[0] + dx, x0[1]];
        Pendulum.dynamics(0.0, &x, &u0, &mut f).unwrap();
        aff.dynamics(0.0, &x, &u0, &mut fa).unwrap();
        assert!((f[1] - fa[1]).abs() < dx * dx);
        assert_eq!(aff.state_frame(), Pendulum.state_frame());
    }
}
