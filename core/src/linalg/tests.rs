//! Tests of the matrix functions.

use super::test_support::{m, max_abs_diff, Rng};
use super::{expm, logm};
use nalgebra::{DMatrix, DVector};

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
