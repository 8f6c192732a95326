//! Linearization of smooth systems: Drake's `Linearize`, and the first-order data that affine
//! and polynomial approximations share.

use nalgebra::{DMatrix, DVector};

use super::LinearSystem;
use crate::error::{Error, Result};
use crate::framework::{SampleTime, System};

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
pub(super) fn fd_jacobian(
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
