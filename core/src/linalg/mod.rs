//! Dense linear algebra the rest of the crate shares: the matrix exponential and logarithm
//! ([`expm`], [`logm`]) and small matrix kernels.
//!
//! A ground-floor module beside [`framework`](crate::framework): it depends on nothing in the
//! crate but [`error`](crate::error).
//!
//! [`expm`] is Higham's scaling and squaring with Padé approximants (2005), [`logm`] is the
//! inverse scaling and squaring method (repeated square roots, then a Padé approximant of
//! `log(I + X)`).

use nalgebra::DMatrix;

mod functions;

pub(crate) use functions::check_log_spectrum;
pub use functions::{expm, logm};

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

#[cfg(test)]
pub(crate) mod test_support;
#[cfg(test)]
mod tests;
