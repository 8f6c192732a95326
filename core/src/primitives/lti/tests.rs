//! Tests of linear systems, their discretization and linearization.

use super::linearize::fd_jacobian;
use super::*;
use crate::linalg::test_support::{m, max_abs_diff, Rng};
use nalgebra::DVector;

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
