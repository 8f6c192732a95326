//! Discretization of continuous linear systems (zero-order hold, Tustin) and its inverse.

use nalgebra::DMatrix;

use super::{check_sample_time, LinearSystem};
use crate::error::{Error, Result};
use crate::framework::SampleTime;
use crate::linalg::{check_log_spectrum, expm, logm, numerically_singular};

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

impl LinearSystem {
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
}

fn rename_error(e: Error, name: &str) -> Error {
    match e {
        Error::InvalidArgument { message, .. } => Error::invalid(name, message),
        other => other,
    }
}

/// `(A_d, B_d)` of the zero-order hold of `(A, B)` over `period`.
fn zoh_blocks(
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
