//! Matrix functions: the exponential, the logarithm, and the square root they use.

use nalgebra::{DMatrix, Schur};

use super::norm1;
use crate::error::{Error, Result};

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
pub(crate) fn check_log_spectrum(a: &DMatrix<f64>) -> std::result::Result<(), String> {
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
