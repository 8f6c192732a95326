//! Tests of the hybrid-system machinery on small systems with known answers (the bouncing
//! ball's analytic checks live with the example in `drake-examples`).

use super::*;
use crate::error::{Error, Result};
use crate::framework::{EventOutcome, Parameter, SampleTime, System};
use crate::{simulate, SimulationOptions, Simulator};

/// xdot = rate, y = x; a parameter "rate".
struct Ramp {
    name: &'static str,
    rate: f64,
}
impl System for Ramp {
    fn name(&self) -> &str {
        self.name
    }
    fn num_continuous_states(&self) -> usize {
        1
    }
    fn num_inputs(&self) -> usize {
        0
    }
    fn num_outputs(&self) -> usize {
        1
    }
    fn dynamics(&self, _: f64, _: &[f64], _: &[f64], xdot: &mut [f64]) -> Result<()> {
        xdot[0] = self.rate;
        Ok(())
    }
    fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
        y[0] = x[0];
        Ok(())
    }
    fn dynamics_jacobian(
        &self,
        _: f64,
        _: &[f64],
        _: &[f64],
        a: &mut [f64],
        _: &mut [f64],
    ) -> Result<bool> {
        a.fill(0.0);
        Ok(true)
    }
    fn parameters(&self) -> Vec<Parameter> {
        vec![Parameter::fixed("rate", self.rate, "slope")]
    }
    fn set_parameter(&mut self, index: usize, value: f64) -> Result<()> {
        if index != 0 {
            return Err(Error::invalid(self.name, "no such parameter"));
        }
        self.rate = value;
        Ok(())
    }
}

fn ramp(name: &'static str, rate: f64) -> Box<dyn System> {
    Box::new(Ramp { name, rate })
}

/// Up at 1 until x = 1, down at 2 until x = 0, and again.
fn sawtooth() -> HybridSystem {
    let mut h = HybridSystem::new("sawtooth");
    let up = h.add_mode("up", ramp("rise", 1.0)).unwrap();
    let down = h.add_mode("down", ramp("fall", -2.0)).unwrap();
    h.add_transition("top", up, Guard::state_above(0, 1.0), move |_, x, _| {
        Ok(Jump::to(down, x.to_vec()))
    })
    .unwrap();
    h.add_transition(
        "bottom",
        down,
        Guard::state_below(0, 0.0),
        move |_, x, _| Ok(Jump::to(up, x.to_vec())),
    )
    .unwrap();
    h
}

fn tight() -> SimulationOptions {
    SimulationOptions::with_tolerance(1e-10)
}

#[test]
fn hybrid_guard_combinators() {
    let a = Guard::new(|_, x, _| x[0]).labeled("a");
    let b = Guard::new(|_, x, _| x[1]).labeled("b");
    let and = a.and(b);
    assert_eq!(and.eval(0.0, &[-1.0, 2.0], &[]), 2.0);
    assert_eq!(and.eval(0.0, &[-1.0, -3.0], &[]), -1.0);
    assert!(and.holds(0.0, &[-1.0, -3.0], &[]));
    let or = Guard::new(|_, x, _| x[0]).or(Guard::new(|_, x, _| x[1]));
    assert_eq!(or.eval(0.0, &[-1.0, 2.0], &[]), -1.0);
    let not = Guard::new(|_, x, _| x[0]).labeled("a").not();
    assert_eq!(not.eval(0.0, &[3.0], &[]), -3.0);
    assert_eq!(not.describe(), "not(a)");
    // Double negation cancels; the operator form is the same as the method.
    let nn = !(!Guard::new(|_, x, _| x[0]).labeled("a"));
    assert_eq!(nn.describe(), "a");
    assert_eq!(nn.eval(0.0, &[3.0], &[]), 3.0);
    // Nested ands flatten; and/or/not compose (De Morgan: not(a or b) = not a and not b).
    let x = [0.3, -0.7, 0.1];
    let f = |i: usize| Guard::new(move |_, x: &[f64], _| x[i]);
    let lhs = f(0).or(f(1)).not();
    let rhs = f(0).not().and(f(1).not());
    assert_eq!(lhs.eval(0.0, &x, &[]), rhs.eval(0.0, &x, &[]));
    let three = f(0).and(f(1)).and(f(2));
    assert_eq!(three.describe(), "and(phi, phi, phi)");
    assert_eq!(three.eval(0.0, &x, &[]), 0.3);
    // Time guards and closures converted with From.
    assert!(Guard::time_reaches(2.0).holds(2.0, &[], &[]));
    let g: Guard = (|t: f64, _: &[f64], _: &[f64]| t - 1.0).into();
    assert_eq!(g.eval(3.0, &[], &[]), 2.0);
}

#[test]
fn hybrid_sawtooth_switch_times_and_output() {
    let h = sawtooth();
    assert_eq!(h.num_states(), 2);
    assert_eq!(h.num_discrete_states(), 1);
    assert_eq!(h.num_zero_crossings(), 2);
    assert!(!h.is_smooth());
    assert_eq!(h.state_frame().coordinates(), &["mode", "x"]);
    assert_eq!(h.integer_states(), vec![0]);
    let sim = simulate(&h, (0.0, 4.0), Some(&[0.0, 0.0]), &tight()).unwrap();
    // Period 1.5: up on [0, 1], down on [1, 1.5], up on [1.5, 2.5], down on [2.5, 3], ...
    for (t, mode, x) in [
        (0.5, 0.0, 0.5),
        (1.25, 1.0, 0.5),
        (2.0, 0.0, 0.5),
        (2.75, 1.0, 0.5),
        (3.75, 0.0, 0.75),
    ] {
        let s = sim.state.eval(t);
        assert_eq!(s[0], mode, "mode at t = {t}");
        assert!((s[1] - x).abs() < 1e-9, "x({t}) = {}", s[1]);
        assert!((sim.output.eval(t)[0] - x).abs() < 1e-9);
    }
    assert_eq!(sim.stats.events, 4);
    // Default initial state: mode 0, mode's own default.
    let mut x0 = [9.0, 9.0];
    h.initial_state(0.0, &[], &mut x0);
    assert_eq!(x0, [0.0, 0.0]);
    // Save and restore of (t, x) continues the same run.
    let mid = simulate(&h, (0.0, 2.2), Some(&[0.0, 0.0]), &tight()).unwrap();
    let rest = simulate(&h, (2.2, 4.0), Some(&mid.final_state), &tight()).unwrap();
    assert_eq!(rest.final_state[0], sim.final_state[0]);
    assert!((rest.final_state[1] - sim.final_state[1]).abs() < 1e-9);
}

#[test]
fn hybrid_modes_of_different_sizes() {
    /// x = [p, v], pdot = v, vdot = -1; y = p.
    struct Fall;
    impl System for Fall {
        fn name(&self) -> &str {
            "fall"
        }
        fn num_continuous_states(&self) -> usize {
            2
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn state_frame(&self) -> crate::Frame {
            crate::Frame::new("fall_x", ["p", "v"])
        }
        fn dynamics(&self, _: f64, x: &[f64], _: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = x[1];
            xdot[1] = -1.0;
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0];
            Ok(())
        }
    }
    let mut h = HybridSystem::new("two sizes");
    let a = h.add_mode("ramp", ramp("ramp", 1.0)).unwrap();
    let b = h.add_mode("fall", Box::new(Fall)).unwrap();
    // At x = 1 the ramp becomes a fall with p = 1 and upward speed 1.
    h.add_transition("launch", a, Guard::state_above(0, 1.0), move |_, x, _| {
        Ok(Jump::to(b, vec![x[0], 1.0]))
    })
    .unwrap();
    assert_eq!(h.num_states(), 3);
    assert_eq!(h.state_frame().coordinates(), &["mode", "xc[0]", "v"]);
    let sim = simulate(&h, (0.0, 2.0), None, &tight()).unwrap();
    // Before the jump the unused slot is zero; after it, p = 1 + s - s^2/2.
    let s = sim.state.eval(0.5);
    assert_eq!((s[0], s[2]), (0.0, 0.0));
    let xf = &sim.final_state;
    assert_eq!(xf[0], 1.0);
    assert!((xf[1] - 1.5).abs() < 1e-9 && xf[2].abs() < 1e-9, "{xf:?}");
    assert_eq!(h.mode_state(xf).unwrap().len(), 2);
    assert_eq!(h.hybrid_state(0, &[0.25]).unwrap(), vec![0.0, 0.25, 0.0]);
    // The active mode's jacobian lands in the hybrid layout (column 0: the mode).
    let mut a_ = vec![7.0; 2 * 3];
    let mut b_ = vec![];
    assert!(h
        .dynamics_jacobian(0.0, &[0.0, 0.5, 0.0], &[], &mut a_, &mut b_)
        .unwrap());
    assert_eq!(a_, vec![0.0; 6]);
    // Fall provides no jacobian.
    assert!(!h
        .dynamics_jacobian(0.0, &[1.0, 0.5, 0.0], &[], &mut a_, &mut b_)
        .unwrap());
}

#[test]
fn hybrid_simultaneous_guards_lowest_index_first() {
    for order in [[1usize, 2], [2, 1]] {
        let mut h = HybridSystem::new("priority");
        let src = h.add_mode("src", ramp("r0", 1.0)).unwrap();
        h.add_mode("one", ramp("r1", 0.0)).unwrap();
        h.add_mode("two", ramp("r2", 0.0)).unwrap();
        for &dest in &order {
            // Both guards are the same function: they fire at the same instant.
            h.add_transition(
                format!("to{dest}"),
                src,
                Guard::state_above(0, 1.0),
                move |_, x, _| Ok(Jump::to(dest, x.to_vec())),
            )
            .unwrap();
        }
        let sim = simulate(&h, (0.0, 2.0), None, &tight()).unwrap();
        assert_eq!(sim.final_state[0], order[0] as f64, "order {order:?}");
    }
}

#[test]
fn hybrid_chained_instantaneous_transitions_iterate() {
    let mut h = HybridSystem::new("chain");
    let a = h.add_mode("a", ramp("ra", 1.0)).unwrap();
    let b = h.add_mode("b", ramp("rb", 5.0)).unwrap();
    let c = h.add_mode("c", ramp("rc", -1.0)).unwrap();
    h.add_transition("a_to_b", a, Guard::state_above(0, 1.0), move |_, x, _| {
        Ok(Jump::to(b, x.to_vec()))
    })
    .unwrap();
    // Always true: b is left at once.
    h.add_transition("b_to_c", b, Guard::new(|_, _, _| -1.0), move |_, x, _| {
        Ok(Jump::to(c, vec![x[0] + 10.0]))
    })
    .unwrap();
    let sim = simulate(&h, (0.0, 2.0), None, &tight()).unwrap();
    // a until t = 1 (x = 1), through b to c at once (x = 11), then down at 1.
    assert_eq!(sim.final_state[0], c as f64);
    assert!((sim.final_state[1] - 10.0).abs() < 1e-9);
    assert_eq!(sim.stats.events, 2);
}

#[test]
fn hybrid_guard_that_stays_triggered_is_chattering() {
    let mut h = HybridSystem::new("stuck");
    let a = h.add_mode("a", ramp("ra", 1.0)).unwrap();
    // The jump leaves x where it is, so the guard stays true: a -> a forever.
    h.add_transition(
        "self_loop",
        a,
        Guard::state_above(0, 1.0),
        move |_, x, _| Ok(Jump::to(a, x.to_vec())),
    )
    .unwrap();
    let err = simulate(&h, (0.0, 3.0), None, &tight()).unwrap_err();
    match &err.error {
        Error::Chattering { system, t, message } => {
            assert_eq!(system, "stuck");
            assert!((t - 1.0).abs() < 1e-9);
            assert!(message.contains("[0]"), "{message}");
        }
        e => panic!("expected chattering, got {e}"),
    }
    assert!(h.zero_crossing_description(0).contains("self_loop"));
    // The trajectory up to the failure is kept.
    assert!((err.partial.final_time - 1.0).abs() < 1e-9);
    assert!((err.partial.state.eval(0.5)[1] - 0.5).abs() < 1e-9);
}

#[test]
fn hybrid_bad_transitions_name_the_parts() {
    let build = |dest: usize, n: usize, status: i32| {
        let mut h = HybridSystem::new("broken");
        let a = h.add_mode("a", ramp("ra", 1.0)).unwrap();
        h.add_mode("b", ramp("rb", 1.0)).unwrap();
        h.add_transition("leap", a, Guard::state_above(0, 1.0), move |_, _, _| {
            Ok(Jump::to(dest, vec![0.0; n]).with_status(status))
        })
        .unwrap();
        h
    };
    let check = |h: HybridSystem, what: &str| {
        let err = simulate(&h, (0.0, 2.0), None, &tight()).unwrap_err();
        match &err.error {
            Error::BadTransition { system, t, message } => {
                assert_eq!(system, "broken");
                assert!((t - 1.0).abs() < 1e-9);
                assert!(message.contains("'leap'") && message.contains("mode 'a'"));
                assert!(message.contains(what), "{message}");
            }
            e => panic!("expected a bad transition, got {e}"),
        }
        assert!((err.partial.final_time - 1.0).abs() < 1e-9);
    };
    check(build(7, 1, 0), "destination mode 7 does not exist");
    check(
        build(1, 3, 0),
        "3 elements for destination mode 'b' (#1), which has 1 states",
    );
    check(build(1, 1, 2), "status 2");
    // Status 1 stops there.
    let sim = simulate(&build(1, 1, STATUS_STOP), (0.0, 2.0), None, &tight()).unwrap();
    assert!(sim.stopped && (sim.final_time - 1.0).abs() < 1e-9);
    assert_eq!(sim.final_state, vec![1.0, 0.0]);
    // A state whose mode index is not a mode.
    let err = simulate(&sawtooth(), (0.0, 1.0), Some(&[2.0, 0.0]), &tight()).unwrap_err();
    assert!(
        matches!(err.error, Error::BadTransition { .. }),
        "{}",
        err.error
    );
}

#[test]
fn hybrid_construction_errors() {
    struct TwoInputs;
    impl System for TwoInputs {
        fn name(&self) -> &str {
            "two_inputs"
        }
        fn num_continuous_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            2
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> Result<()> {
            Ok(())
        }
        fn output(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> Result<()> {
            Ok(())
        }
    }
    let mut h = sawtooth();
    let e = h.add_mode("wide", Box::new(TwoInputs)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::WrongSize {
                expected: 0,
                got: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("mode 'wide'"));
    let e = h.add_mode("up", ramp("again", 1.0)).unwrap_err();
    assert!(e.to_string().contains("already used"));
    let e = h
        .add_transition("nowhere", 5, Guard::new(|_, _, _| 1.0), |_, x, _| {
            Ok(Jump::to(0, x.to_vec()))
        })
        .unwrap_err();
    assert!(
        e.to_string().contains("source mode 5 does not exist"),
        "{e}"
    );
    // A state guard past the mode's one state is refused when the transition is added.
    let e = h
        .add_transition(
            "past",
            0,
            Guard::state_below(0, 1.0).and(Guard::state_above(3, 0.0)),
            |_, x, _| Ok(Jump::to(0, x.to_vec())),
        )
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("transition 'past': guard and(x[0] - 1, 0 - x[3]) reads x[3], but mode 'up' has 1 state(s)"),
        "{e}"
    );
    assert!(Guard::state_below(2, 0.0).eval(0.0, &[1.0], &[]).is_nan());
    assert!(h.set_initial_mode(2).is_err());
    h.set_initial_mode(1).unwrap();
    let mut x0 = [0.0; 2];
    h.initial_state(0.0, &[], &mut x0);
    assert_eq!(x0[0], 1.0);
}

#[test]
fn hybrid_discrete_and_mixed_modes() {
    /// Counter: x[n+1] = x[n] + 1 every 0.1 s; y = x.
    struct Counter;
    impl System for Counter {
        fn name(&self) -> &str {
            "counter"
        }
        fn num_continuous_states(&self) -> usize {
            0
        }
        fn num_discrete_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn sample_times(&self) -> Vec<SampleTime> {
            vec![SampleTime::periodic(0.1)]
        }
        fn dynamics(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> Result<()> {
            Ok(())
        }
        fn update(&self, _: f64, _: &[usize], x: &[f64], _: &[f64], xd: &mut [f64]) -> Result<()> {
            xd[0] = x[0] + 1.0;
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0];
            Ok(())
        }
    }
    let mut h = HybridSystem::new("count then ramp");
    let count = h.add_mode("count", Box::new(Counter)).unwrap();
    let rise = h.add_mode("rise", ramp("rise", 1.0)).unwrap();
    // When the counter reaches 5 (a guard made true by an update), ramp up from 5.
    h.add_transition("done", count, Guard::state_above(0, 5.0), move |_, x, _| {
        Ok(Jump::to(rise, vec![x[0]]))
    })
    .unwrap();
    assert_eq!(h.sample_times(), vec![SampleTime::periodic(0.1)]);
    assert_eq!((h.num_discrete_states(), h.num_continuous_states()), (2, 1));
    let sim = simulate(&h, (0.0, 1.0), None, &tight()).unwrap();
    // Updates at 0, 0.1, 0.2, 0.3, 0.4 make the counter 5 at t = 0.4: from then on, ramp.
    let xf = &sim.final_state;
    assert_eq!((xf[0], xf[1]), (1.0, 0.0), "{xf:?}");
    assert!((xf[2] - 5.6).abs() < 1e-9, "{xf:?}");
    // Non-contiguous layout: a mode with 1 discrete and 1 continuous state while another has
    // 2 discrete states. Its state is gathered from slots xd[0] and xc[0].
    struct Mixed;
    impl System for Mixed {
        fn name(&self) -> &str {
            "mixed"
        }
        fn num_continuous_states(&self) -> usize {
            1
        }
        fn num_discrete_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _: f64, x: &[f64], _: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = x[0]; // the rate is the discrete state
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[1];
            Ok(())
        }
    }
    struct Pair;
    impl System for Pair {
        fn name(&self) -> &str {
            "pair"
        }
        fn num_continuous_states(&self) -> usize {
            0
        }
        fn num_discrete_states(&self) -> usize {
            2
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> Result<()> {
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0] + x[1];
            Ok(())
        }
    }
    let mut h = HybridSystem::new("layout");
    let p = h.add_mode("pair", Box::new(Pair)).unwrap();
    let m = h.add_mode("mixed", Box::new(Mixed)).unwrap();
    h.add_transition("go", p, Guard::time_reaches(0.5), move |_, x, _| {
        Ok(Jump::to(m, vec![x[0], x[1]]))
    })
    .unwrap();
    assert_eq!(h.num_states(), 4);
    let sim = simulate(&h, (0.0, 1.5), Some(&[0.0, 2.0, 3.0, 0.0]), &tight()).unwrap();
    // At 0.5: mixed with rate 2 starting from 3: at 1.5, 5; slot xd[1] is zero.
    let xf = &sim.final_state;
    assert_eq!((xf[0], xf[1], xf[2]), (1.0, 2.0, 0.0), "{xf:?}");
    assert!((xf[3] - 5.0).abs() < 1e-9);
    assert!((sim.output.eval(1.5)[0] - 5.0).abs() < 1e-9);
    assert_eq!(h.mode_state(xf).unwrap(), vec![2.0, xf[3]]);
}

#[test]
fn hybrid_mode_zero_crossings_are_forwarded() {
    /// xdot = 1, and its own event: at x = 0.5, x is reset to 0 (counted in the output).
    struct Resetting;
    impl System for Resetting {
        fn name(&self) -> &str {
            "resetting"
        }
        fn num_continuous_states(&self) -> usize {
            1
        }
        fn num_discrete_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _: f64, _: &[f64], _: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = 1.0;
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0];
            Ok(())
        }
        fn num_zero_crossings(&self) -> usize {
            1
        }
        fn zero_crossings(&self, _: f64, x: &[f64], _: &[f64], z: &mut [f64]) -> Result<()> {
            z[0] = 0.5 - x[1];
            Ok(())
        }
        fn handle_event(
            &self,
            _: f64,
            x: &mut [f64],
            _: &[f64],
            _: &[usize],
        ) -> Result<EventOutcome> {
            x[0] += 1.0;
            x[1] = 0.0;
            Ok(EventOutcome::CONTINUE)
        }
    }
    let mut h = HybridSystem::new("forward");
    let r = h.add_mode("resetting", Box::new(Resetting)).unwrap();
    let done = h.add_mode("done", ramp("idle", 0.0)).unwrap();
    h.add_transition("finish", r, Guard::time_reaches(1.75), move |_, x, _| {
        Ok(Jump::to(done, vec![x[0]]))
    })
    .unwrap();
    assert_eq!(h.num_zero_crossings(), 2);
    assert!(h.zero_crossing_description(1).contains("mode 'resetting'"));
    let sim = simulate(&h, (0.0, 3.0), None, &tight()).unwrap();
    // Resets at 0.5, 1.0, 1.5; then at 1.75 the count 3 moves to the idle mode's state.
    assert_eq!(sim.final_state[0], 1.0);
    assert_eq!(sim.final_state[1], 0.0);
    assert!(
        (sim.final_state[2] - 3.0).abs() < 1e-12,
        "{:?}",
        sim.final_state
    );
}

#[test]
fn hybrid_parameters_are_prefixed_and_forwarded() {
    let mut h = sawtooth();
    let names: Vec<String> = h.parameters().into_iter().map(|p| p.name).collect();
    assert_eq!(names, ["up.rate", "down.rate"]);
    h.set_parameter(1, -4.0).unwrap();
    assert_eq!(h.parameters()[1].value, -4.0);
    assert!(h.set_parameter(2, 0.0).is_err());
    // Falling at 4 now: down on [1, 1.25].
    let sim = simulate(&h, (0.0, 1.5), Some(&[0.0, 0.0]), &tight()).unwrap();
    assert!((sim.final_state[1] - 0.25).abs() < 1e-9);
    assert_eq!(h.mode_index("down"), Some(1));
    assert_eq!(h.transition_name(1), Some("bottom"));
    assert_eq!(h.transition_source(1), Some(1));
    assert!(!h.time_invariant());
    h.set_time_invariant_transitions(true);
    assert!(!h.time_invariant()); // Ramp keeps the conservative default
}

#[test]
fn hybrid_zeno_without_stop_is_reported() {
    /// A ball that never stops: the bounces accumulate at a finite time.
    struct Flight;
    impl System for Flight {
        fn name(&self) -> &str {
            "flight"
        }
        fn num_continuous_states(&self) -> usize {
            2
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _: f64, x: &[f64], _: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = x[1];
            xdot[1] = -9.81;
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0];
            Ok(())
        }
    }
    let mut h = HybridSystem::new("zeno ball");
    let f = h.add_mode("flight", Box::new(Flight)).unwrap();
    h.add_transition(
        "bounce",
        f,
        Guard::state_below(0, 0.0).and(Guard::state_below(1, 0.0)),
        move |_, x, _| Ok(Jump::to(f, vec![x[0], -0.5 * x[1]])),
    )
    .unwrap();
    // Drop from 1 m: t_inf = t1 (1 + 2 * 0.5 / (1 - 0.5)) = 3 t1.
    let t1 = (2.0 / 9.81f64).sqrt();
    let mut sim = Simulator::new(&h, 0.0, Some(&[0.0, 1.0, 0.0]), tight()).unwrap();
    let err = sim.advance_to(10.0).unwrap_err();
    eprintln!("zeno: {err} after {} events", sim.stats().events);
    assert!(
        matches!(
            err,
            Error::Chattering { .. } | Error::StepSizeUnderflow { .. }
        ),
        "{err}"
    );
    // Stopped near the accumulation time, never beyond it by more than the tolerances.
    assert!((sim.time() - 3.0 * t1).abs() < 1e-6, "t = {}", sim.time());
}
