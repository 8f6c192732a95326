//! The integrators' shared ground: per-simulation buffers ([`Workspace`]), the step-size
//! bookkeeping every adaptive method uses, stage storage, and the checks on derivatives.
//! The methods themselves live in `integrators.rs` and `dop853.rs`; both depend on this
//! module and not on each other (`integrators::step` dispatches).

use super::options::{Integrator, SimulationOptions, Stats};
use crate::error::{Error, Result};
use crate::framework::System;
use crate::trajectory::COEFFS;

/// Per-simulation buffers of an integrator (allocated once).
pub(crate) struct Workspace {
    pub(super) method: Integrator,
    pub(super) nc: usize,
    /// The next step size to try (adaptive methods); 0 until chosen.
    pub h: f64,
    /// Stage derivatives: 7 blocks of `nc`.
    pub(super) k: Vec<f64>,
    /// Whether `k[0..nc]` holds `f(t, x)` at the current point.
    pub(super) f0_valid: bool,
    /// Whether `k[6*nc..]` holds `f(t1, x_new)` after an accepted step.
    pub(super) f1_valid: bool,
    /// Full-size stage state.
    pub(super) xs: Vec<f64>,
    /// Full-size state at the end of the accepted step.
    pub x_new: Vec<f64>,
    /// Dense-output coefficients of `x_c`: element i's powers at `dense[i*COEFFS..]` (empty
    /// while not needed by a method that skips them, see [`set_need_dense`](Self::set_need_dense)).
    pub dense: Vec<f64>,
    /// SDIRK4's stage derivative and error (empty for the other methods).
    pub(super) err: Vec<f64>,
    /// DOP853 stage derivatives (16 blocks of `nc`), allocated on first use.
    pub(super) k853: Vec<f64>,
    /// Dormand-Prince stage buffers for the general (heap) path (boxed: a simulator that
    /// never uses them stays small, which makes moving it cheap).
    pub(super) stages: Option<Box<Stages<Vec<f64>>>>,
    /// Whether the dense-output coefficients are needed (recording or zero crossings); when
    /// not, Dormand-Prince skips computing them.
    pub(super) need_dense: bool,
    pub(super) facold: f64,
    /// `ln(facold)`, kept beside it so that the PI controller takes one `ln` and one `exp`
    /// per step instead of two `powf` (derived: not part of [`IntegratorMemory`]).
    pub(super) ln_facold: f64,
    pub(super) last_rejected: bool,
    pub(super) sdirk: Option<Box<SdirkWork>>,
}

pub(super) struct SdirkWork {
    pub(super) z: Vec<f64>,
    pub(super) jac: nalgebra::DMatrix<f64>,
    pub(super) dfdu: Vec<f64>,
    pub(super) dfdx_full: Vec<f64>,
    pub(super) rhs: nalgebra::DVector<f64>,
}

/// What an integrator remembers between steps: the step-size controller's state and the
/// cached derivative at the current point (saved with a simulator's state, so that a
/// restored run continues bit for bit).
#[derive(Clone, Debug, PartialEq)]
pub struct IntegratorMemory {
    /// The next step size to try (0: not chosen yet).
    pub h: f64,
    /// The PI controller's previous error.
    pub facold: f64,
    /// Whether the last attempt was rejected.
    pub last_rejected: bool,
    /// Whether `f0` holds the derivative at the current point.
    pub f0_valid: bool,
    /// The derivative at the current point (`nc` elements).
    pub f0: Vec<f64>,
}

/// The PI controller's previous error before any step (and its floor).
pub(super) const FACOLD0: f64 = 1e-4;

/// The end of an accepted step.
pub(crate) struct Accepted {
    pub t1: f64,
}

impl Workspace {
    /// Buffers for `method` on `nc` continuous of `n` states; `need_dense`: see
    /// [`set_need_dense`](Self::set_need_dense).
    pub fn new(method: Integrator, nc: usize, n: usize, need_dense: bool) -> Self {
        let is_sdirk = matches!(method, Integrator::Sdirk4);
        let sdirk = is_sdirk.then(|| {
            Box::new(SdirkWork {
                z: vec![0.0; 5 * nc],
                jac: nalgebra::DMatrix::zeros(nc, nc),
                dfdu: Vec::new(),
                dfdx_full: vec![0.0; nc * n],
                rhs: nalgebra::DVector::zeros(nc),
            })
        });
        let mut ws = Workspace {
            method,
            nc,
            h: 0.0,
            k: vec![0.0; 7 * nc],
            f0_valid: false,
            f1_valid: false,
            xs: vec![0.0; n],
            x_new: vec![0.0; n],
            dense: Vec::new(),
            err: if is_sdirk { vec![0.0; nc] } else { Vec::new() },
            need_dense,
            k853: Vec::new(),
            stages: None,
            facold: FACOLD0,
            ln_facold: FACOLD0.ln(),
            last_rejected: false,
            sdirk,
        };
        ws.set_need_dense(need_dense);
        ws
    }

    /// Whether the caller reads the dense output (recording, event location). The
    /// Dormand-Prince methods then compute it; the others always write it. Without a reader
    /// and a writer the coefficient buffer is not allocated (a run's fixed cost).
    pub fn set_need_dense(&mut self, need_dense: bool) {
        self.need_dense = need_dense;
        let written = need_dense
            || !matches!(
                self.method,
                Integrator::DormandPrince45 | Integrator::DormandPrince853
            );
        if written && self.dense.is_empty() {
            self.dense = vec![0.0; COEFFS * self.nc];
        }
    }

    /// The step-size memory and cached derivative.
    pub fn memory(&self) -> IntegratorMemory {
        IntegratorMemory {
            h: self.h,
            facold: self.facold,
            last_rejected: self.last_rejected,
            f0_valid: self.f0_valid,
            f0: self.k[..self.nc].to_vec(),
        }
    }

    /// [`memory`](Self::memory) into `m` without allocating.
    pub fn memory_into(&self, m: &mut IntegratorMemory) {
        m.h = self.h;
        m.facold = self.facold;
        m.last_rejected = self.last_rejected;
        m.f0_valid = self.f0_valid;
        m.f0.copy_from_slice(&self.k[..self.nc]);
    }

    /// Restores memory taken with [`memory`](Self::memory) (`m.f0` has `nc` elements).
    pub fn restore_memory(&mut self, m: &IntegratorMemory) {
        self.h = m.h;
        self.facold = m.facold;
        self.ln_facold = m.facold.ln();
        self.last_rejected = m.last_rejected;
        self.f0_valid = m.f0_valid;
        self.k[..self.nc].copy_from_slice(&m.f0);
        self.f1_valid = false;
    }

    /// Forgets the step-size memory and the cached derivatives, as a new workspace has none
    /// (the buffers are kept).
    pub fn forget(&mut self) {
        self.h = 0.0;
        self.facold = FACOLD0;
        self.ln_facold = FACOLD0.ln();
        self.last_rejected = false;
        self.invalidate();
    }

    /// The state or input changed: the cached derivative is stale.
    #[inline]
    pub fn invalidate(&mut self) {
        self.f0_valid = false;
        self.f1_valid = false;
    }

    /// The step to attempt from `t0` towards `t_end`: the suggested one capped by `max_step`,
    /// stretched to land on `t_end` when that is within 1% (then `last` is true). Errors with a
    /// step-size underflow (or the NaN that caused it) when it has become too small.
    #[inline]
    pub(super) fn propose_step(
        &self,
        name: &str,
        opts: &SimulationOptions,
        t0: f64,
        t_end: f64,
        nan_seen: bool,
    ) -> Result<(f64, bool)> {
        let h = self.h.min(opts.max_step);
        if t0 + 1.01 * h >= t_end {
            return Ok((t_end - t0, true));
        }
        let hmin = min_step(opts, t0);
        if h < hmin {
            return Err(underflow(name, t0, h, hmin, nan_seen));
        }
        Ok((h, false))
    }

    /// Bookkeeping of an accepted step of size `h` whose controller proposes `hnew` for the
    /// next one (`last`: the step was cut to reach its target). After a rejection the next step
    /// may not grow; a last step cut short says little about the step size, so it only
    /// shrinks the suggestion when it was nearly full size (a step cut to a few ulps would
    /// otherwise leave a tiny `h` behind).
    #[inline]
    pub(super) fn accept_step(
        &mut self,
        h: f64,
        hnew: f64,
        last: bool,
        max_step: f64,
        stats: &mut Stats,
    ) {
        let hnew = if self.last_rejected {
            hnew.min(h)
        } else {
            hnew
        };
        self.last_rejected = false;
        stats.steps += 1;
        if !last || (hnew < self.h && h >= 0.5 * self.h.min(max_step)) {
            self.h = hnew;
        }
    }

    /// Bookkeeping of a rejected step: try `hnew` next.
    #[inline]
    pub(super) fn reject_step(&mut self, hnew: f64, stats: &mut Stats) {
        stats.rejected_steps += 1;
        self.h = hnew;
        self.last_rejected = true;
    }

    /// After an accepted, untruncated step: reuse `f(t1, x1)` as the next step's `f0`.
    #[inline]
    pub fn accept_fsal(&mut self) {
        if self.f1_valid {
            let nc = self.nc;
            // An element loop: for the few states of small systems it beats a call to memmove.
            for i in 0..nc {
                self.k[i] = self.k[6 * nc + i];
            }
            self.f0_valid = true;
        } else {
            self.f0_valid = false;
        }
        self.f1_valid = false;
    }
}

/// Evaluates the dense output at `theta` into `out` (`nc` elements).
#[inline]
pub(crate) fn eval_dense(dense: &[f64], th: f64, out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate() {
        let c = &dense[i * COEFFS..(i + 1) * COEFFS];
        *o = crate::trajectory::horner(c, th);
    }
}

#[inline]
pub(super) fn deriv<S: System + ?Sized>(
    sys: &S,
    t: f64,
    x: &[f64],
    u: &[f64],
    out: &mut [f64],
    stats: &mut Stats,
) -> Result<()> {
    stats.derivative_evaluations += 1;
    sys.dynamics(t, x, u, out)
}

#[inline]
pub(super) fn min_step(opts: &SimulationOptions, t: f64) -> f64 {
    opts.min_step.max(16.0 * f64::EPSILON * t.abs().max(1e-300))
}

pub(super) fn underflow(sys_name: &str, t: f64, h: f64, hmin: f64, nan_seen: bool) -> Error {
    if nan_seen {
        Error::NotFinite {
            system: sys_name.into(),
            t,
            what: "derivative".into(),
            detail: format!(
                "the dynamics returned NaN or infinity for every trial step down to h = {h:e}"
            ),
        }
    } else {
        Error::StepSizeUnderflow {
            system: sys_name.into(),
            t,
            h,
            h_min: hmin,
        }
    }
}

pub(super) fn name_state<S: System + ?Sized>(sys: &S, e: Error, nd: usize) -> Error {
    match e {
        Error::NotFinite {
            system,
            t,
            what,
            detail,
        } => {
            let i: Option<usize> = detail
                .strip_prefix("element ")
                .and_then(|s| s.split(' ').next())
                .and_then(|s| s.parse().ok());
            let name = i
                .and_then(|i| sys.state_frame().coordinates().get(nd + i).cloned())
                .unwrap_or_default();
            Error::NotFinite {
                system,
                t,
                what: format!("{what} of {name}"),
                detail,
            }
        }
        e => e,
    }
}

/// Scaled RMS norm of `e` with weights `atol + rtol * max(|a|, |b|)`.
#[inline]
pub(super) fn err_norm(e: &[f64], a: &[f64], b: &[f64], rtol: f64, atol: f64) -> f64 {
    let mut s = 0.0;
    for i in 0..e.len() {
        let sk = atol + rtol * a[i].abs().max(b[i].abs());
        let q = e[i] / sk;
        s += q * q;
    }
    (s / e.len().max(1) as f64).sqrt()
}

/// Hairer's initial step size choice (dopri5 `hinit`).
#[allow(clippy::too_many_arguments)]
pub(super) fn initial_step<S: System + ?Sized>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    t0: f64,
    x: &[f64],
    u: &[f64],
    stats: &mut Stats,
    order: f64,
) -> Result<f64> {
    let nc = ws.nc;
    let nd = x.len() - nc;
    let (rtol, atol) = (opts.rtol, opts.atol);
    let xc = &x[nd..];
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..nc {
        let sk = atol + rtol * xc[i].abs();
        dnf += (ws.k[i] / sk).powi(2);
        dny += (xc[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(opts.max_step);
    for i in 0..nc {
        ws.xs[nd + i] = xc[i] + h * ws.k[i];
    }
    let (k0, rest) = ws.k.split_at_mut(nc);
    deriv(sys, t0 + h, &ws.xs, u, &mut rest[..nc], stats)?;
    let mut der2 = 0.0;
    for i in 0..nc {
        let sk = atol + rtol * xc[i].abs();
        der2 += ((rest[i] - k0[i]) / sk).powi(2);
    }
    let der2 = (der2 / nc as f64).sqrt() / h;
    let der12 = der2.abs().max((dnf / nc as f64).sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / order)
    };
    let h = (100.0 * h).min(h1).min(opts.max_step);
    Ok(if h.is_finite() && h > 0.0 { h } else { 1e-6 })
}

/// Stage buffers: heap vectors for any size, or fixed-size arrays for small purely
/// continuous systems, so that the same Dormand-Prince code compiles to a loop whose state
/// stays in registers when the size is known (the framework's small-system fast path).
pub(super) trait Buf {
    /// Length known at compile time (arrays), or `None`.
    const LEN: Option<usize>;
    fn s(&self) -> &[f64];
    fn m(&mut self) -> &mut [f64];
}

impl Buf for Vec<f64> {
    const LEN: Option<usize> = None;
    #[inline(always)]
    fn s(&self) -> &[f64] {
        self
    }
    #[inline(always)]
    fn m(&mut self) -> &mut [f64] {
        self
    }
}

impl<const N: usize> Buf for [f64; N] {
    const LEN: Option<usize> = Some(N);
    #[inline(always)]
    fn s(&self) -> &[f64] {
        self
    }
    #[inline(always)]
    fn m(&mut self) -> &mut [f64] {
        self
    }
}

/// Dormand-Prince stage storage: the seven stage derivatives, the stage state, the new state
/// (both full-size `[x_d; x_c]`) and the error estimate.
/// `K` holds `nc` elements (stage derivatives, error), `X` the full state `[x_d; x_c]`.
pub(crate) struct Stages<K, X = K> {
    pub(super) k: [K; 7],
    pub(super) xs: X,
    pub(super) xn: X,
    pub(super) err: K,
}

impl Stages<Vec<f64>> {
    pub(super) fn new(nc: usize, n: usize) -> Self {
        Stages {
            k: std::array::from_fn(|_| vec![0.0; nc]),
            xs: vec![0.0; n],
            xn: vec![0.0; n],
            err: vec![0.0; nc],
        }
    }
}

/// Checks that every element of `v` is finite; the error names the system, time and element.
pub(crate) fn check_finite(system: &str, t: f64, what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NotFinite {
            system: system.into(),
            t,
            what: what.into(),
            detail: format!("element {i} is {}", v[i]),
        }),
    }
}
