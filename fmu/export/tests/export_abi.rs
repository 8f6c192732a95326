//! The ABI layer driven in process (no shared library): panics become fmi2Fatal, Model
//! Exchange event iteration (handle_event, iterate, stop), time events, Co-Simulation
//! stops mid-step, and FMI 3.0 steps that nothing pauses against FMI 2.0's.

use std::ffi::CString;
use std::os::raw::c_int;
use std::ptr::null_mut;

use drake_core::{EventOutcome, Result, SampleTime, System};
use drake_fmu_export::ffi::*;
use drake_fmu_export::layout::Layout;
use drake_fmu_export::layout3::Layout3;
use drake_fmu_export::{abi, abi3, ffi3};
use drake_fmu_export::{Exported, FmuOptions, Form3};

/// A falling point that bounces at 0 (guard -> handler flips v), asks for a second event pass
/// once (iterate), stops when the flipped speed is below 1, and panics when x exceeds 100.
/// A discrete counter increments every 0.5 s.
struct Toy;
impl System for Toy {
    fn name(&self) -> &str {
        "Toy"
    }
    fn num_continuous_states(&self) -> usize {
        2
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
        vec![SampleTime::periodic(0.5)]
    }
    fn initial_state(&self, _t0: f64, _u: &[f64], x: &mut [f64]) {
        x.copy_from_slice(&[0.0, 1.0, 0.0]);
    }
    fn dynamics(&self, _t: f64, x: &[f64], _u: &[f64], xdot: &mut [f64]) -> Result<()> {
        assert!(x[1] <= 100.0, "the toy model exploded");
        xdot[0] = x[2];
        xdot[1] = -9.81;
        Ok(())
    }
    fn update(&self, _t: f64, _h: &[usize], x: &[f64], _u: &[f64], xd: &mut [f64]) -> Result<()> {
        xd[0] = x[0] + 1.0;
        Ok(())
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
        y[0] = x[1];
        Ok(())
    }
    fn num_zero_crossings(&self) -> usize {
        1
    }
    fn zero_crossings(&self, _t: f64, x: &[f64], _u: &[f64], z: &mut [f64]) -> Result<()> {
        z[0] = x[1].max(x[2]);
        Ok(())
    }
    fn handle_event(
        &self,
        _t: f64,
        x: &mut [f64],
        _u: &[f64],
        _tr: &[usize],
    ) -> Result<EventOutcome> {
        if x[2] < 0.0 {
            x[2] *= -0.5;
            x[1] = 0.0;
            return Ok(EventOutcome {
                stop: x[2] < 1.0,
                iterate: true,
            });
        }
        Ok(EventOutcome::CONTINUE)
    }
}

struct M;
impl Exported for M {
    type System = Toy;
    fn new() -> Toy {
        Toy
    }
}

fn guid() -> CString {
    CString::new(Layout::new(&Toy, &FmuOptions::default()).guid).unwrap()
}

fn new(kind: c_int) -> fmi2Component {
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let name = CString::new("toy").unwrap();
    // SAFETY: valid strings and callbacks.
    let c = unsafe {
        abi::instantiate::<M>(
            name.as_ptr(),
            kind,
            guid().as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    c
}

fn get(c: fmi2Component, vr: u32) -> f64 {
    let mut v = 0.0;
    // SAFETY: valid instance and buffers.
    assert_eq!(
        unsafe { abi::get_real::<M>(c, &vr, 1, &mut v) },
        fmi2Status::fmi2OK
    );
    v
}

// Real value references: 0 y, 1 x[1] (position), 2 x[2] (velocity), 3 der(x[1]), 4 der(x[2]), 5 xd.
const POS: u32 = 1;
const VEL: u32 = 2;
const XD: u32 = 5;

#[test]
fn model_exchange_event_iteration() {
    let c = new(0);
    // SAFETY: `c` is a live instance throughout.
    unsafe {
        assert_eq!(abi::enter_initialization_mode::<M>(c), fmi2Status::fmi2OK);
        assert_eq!(abi::exit_initialization_mode::<M>(c), fmi2Status::fmi2OK);
        let mut info = fmi2EventInfo::default();
        assert_eq!(
            abi::new_discrete_states::<M>(c, &mut info),
            fmi2Status::fmi2OK
        );
        // The sample hit at t = 0 ran; the next time event is the hit at 0.5.
        assert_eq!(get(c, XD), 1.0);
        assert_eq!(info.nextEventTimeDefined, 1);
        assert_eq!(info.nextEventTime, 0.5);
        assert_eq!(info.newDiscreteStatesNeeded, 0);
        assert_eq!(abi::enter_continuous_time_mode::<M>(c), fmi2Status::fmi2OK);
        // The master moves the point below the ground, falling at 4 m/s.
        assert_eq!(abi::set_time::<M>(c, 0.3), fmi2Status::fmi2OK);
        let x = [-1e-9, -4.0];
        assert_eq!(
            abi::set_continuous_states::<M>(c, x.as_ptr(), 2),
            fmi2Status::fmi2OK
        );
        let (mut enter, mut term) = (0, 0);
        assert_eq!(
            abi::completed_integrator_step::<M>(c, 1, &mut enter, &mut term),
            fmi2Status::fmi2OK
        );
        assert_eq!((enter, term), (1, 0), "the crossing asks for event mode");
        assert_eq!(abi::enter_event_mode::<M>(c), fmi2Status::fmi2OK);
        assert_eq!(
            abi::new_discrete_states::<M>(c, &mut info),
            fmi2Status::fmi2OK
        );
        assert_eq!(get(c, VEL), 2.0);
        assert_eq!(info.valuesOfContinuousStatesChanged, 1);
        assert_eq!(
            info.newDiscreteStatesNeeded, 1,
            "the handler asked to iterate"
        );
        assert_eq!(info.terminateSimulation, 0);
        // Second pass: z = max(0, 2) > 0 fires nothing.
        assert_eq!(
            abi::new_discrete_states::<M>(c, &mut info),
            fmi2Status::fmi2OK
        );
        assert_eq!(info.newDiscreteStatesNeeded, 0);
        assert_eq!(get(c, XD), 1.0, "no sample hit at 0.3");
        // The time event at 0.5 updates the counter.
        abi::set_time::<M>(c, 0.5);
        abi::enter_event_mode::<M>(c);
        assert_eq!(
            abi::new_discrete_states::<M>(c, &mut info),
            fmi2Status::fmi2OK
        );
        assert_eq!(get(c, XD), 2.0);
        assert_eq!(info.nextEventTime, 1.0);
        assert_eq!(abi::enter_continuous_time_mode::<M>(c), fmi2Status::fmi2OK);
        // A slow impact stops the simulation.
        let x = [-1e-9, -1.0];
        abi::set_time::<M>(c, 0.6);
        abi::set_continuous_states::<M>(c, x.as_ptr(), 2);
        abi::completed_integrator_step::<M>(c, 1, &mut enter, &mut term);
        assert_eq!(enter, 1);
        abi::enter_event_mode::<M>(c);
        assert_eq!(
            abi::new_discrete_states::<M>(c, &mut info),
            fmi2Status::fmi2OK
        );
        assert_eq!(info.terminateSimulation, 1);
        abi::free_instance::<M>(c);
    }
}

#[test]
fn co_simulation_stop_mid_step_is_discard_with_last_successful_time() {
    let c = new(1);
    // SAFETY: `c` is a live instance throughout.
    unsafe {
        abi::enter_initialization_mode::<M>(c);
        abi::exit_initialization_mode::<M>(c);
        // From height 1 at rest: impact at sqrt(2/9.81) with speed 4.43 -> 2.21, flight
        // 0.45 s, next impact speed 2.21 -> 1.11, then 1.11 -> 0.55 < 1: stop.
        let mut t = 0.0;
        let mut status = fmi2Status::fmi2OK;
        while status == fmi2Status::fmi2OK && t < 10.0 {
            status = abi::do_step::<M>(c, t, 1.0, 1);
            t += 1.0;
        }
        assert_eq!(status, fmi2Status::fmi2Discard);
        let mut stopped = 0;
        assert_eq!(
            abi::get_boolean_status::<M>(c, fmi2Terminated, &mut stopped),
            fmi2Status::fmi2OK
        );
        assert_eq!(stopped, 1);
        let mut last = 0.0;
        abi::get_real_status::<M>(c, fmi2LastSuccessfulTime, &mut last);
        let t1 = (2.0f64 / 9.81).sqrt();
        let v1 = 9.81 * t1;
        let exact = t1 + 2.0 * (0.5 * v1) / 9.81 + 2.0 * (0.25 * v1) / 9.81;
        assert!(
            (last - exact).abs() < 1e-6,
            "stopped at {last}, exact {exact}"
        );
        assert_eq!(
            abi::do_step::<M>(c, last, 1.0, 1),
            fmi2Status::fmi2Error,
            "StepFailed: no more steps"
        );
        assert_eq!(abi::terminate::<M>(c), fmi2Status::fmi2OK);
        abi::free_instance::<M>(c);
    }
}

#[test]
fn a_panic_in_the_model_is_fatal_and_never_unwinds() {
    let c = new(1);
    // SAFETY: `c` is a live instance throughout.
    unsafe {
        abi::enter_initialization_mode::<M>(c);
        abi::exit_initialization_mode::<M>(c);
        // Throw the point upwards past 100 m: the model's assert panics inside dynamics.
        let vr = [POS];
        assert_eq!(
            abi::set_real::<M>(c, vr.as_ptr(), 1, [1.0].as_ptr()),
            fmi2Status::fmi2Error,
            "states are not settable after init"
        );
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(abi::get_fmu_state::<M>(c, &mut s), fmi2Status::fmi2OK);
        abi::free_fmu_state::<M>(c, &mut s);
        let c2 = new(1);
        abi::set_real::<M>(c2, [VEL].as_ptr(), 1, [1000.0].as_ptr());
        abi::enter_initialization_mode::<M>(c2);
        abi::exit_initialization_mode::<M>(c2);
        assert_eq!(abi::do_step::<M>(c2, 0.0, 1.0, 1), fmi2Status::fmi2Fatal);
        let mut y = 0.0;
        assert_eq!(
            abi::get_real::<M>(c2, [0].as_ptr(), 1, &mut y),
            fmi2Status::fmi2Error,
            "Fatal: nothing but free"
        );
        assert_eq!(abi::reset::<M>(c2), fmi2Status::fmi2Error);
        abi::free_instance::<M>(c2);
        abi::free_instance::<M>(c);
    }
}

/// Rotation on the unit circle with the constraint `x^2 + y^2 = 1`, projected.
struct Circle;
impl System for Circle {
    fn name(&self) -> &str {
        "Circle"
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
    fn initial_state(&self, _t0: f64, _u: &[f64], x: &mut [f64]) {
        x.copy_from_slice(&[1.0, 0.0]);
    }
    fn dynamics(&self, _t: f64, x: &[f64], _u: &[f64], xdot: &mut [f64]) -> Result<()> {
        xdot[0] = -x[1];
        xdot[1] = x[0];
        Ok(())
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
        y[0] = x[0];
        Ok(())
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn constraints(&self, x: &[f64], phi: &mut [f64]) -> Result<()> {
        phi[0] = x[0] * x[0] + x[1] * x[1] - 1.0;
        Ok(())
    }
}

struct C;
impl Exported for C {
    type System = Circle;
    fn new() -> Circle {
        Circle
    }
    fn options() -> FmuOptions {
        let mut o = FmuOptions::default();
        o.simulation.project_constraints = true;
        o
    }
}

#[test]
fn model_exchange_projection_signals_changed_states() {
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let name = CString::new("circle").unwrap();
    let guid = CString::new(Layout::new(&Circle, &C::options()).guid).unwrap();
    // SAFETY: valid arguments; `c` is live until freed.
    unsafe {
        let c = abi::instantiate::<C>(name.as_ptr(), 0, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        abi::enter_initialization_mode::<C>(c);
        abi::exit_initialization_mode::<C>(c);
        let mut info = fmi2EventInfo::default();
        abi::new_discrete_states::<C>(c, &mut info);
        assert_eq!(info.valuesOfContinuousStatesChanged, 0);
        abi::enter_continuous_time_mode::<C>(c);
        // An integrator drifted off the circle.
        let x = [1.1, 0.2];
        abi::set_continuous_states::<C>(c, x.as_ptr(), 2);
        let (mut enter, mut term) = (0, 0);
        abi::completed_integrator_step::<C>(c, 1, &mut enter, &mut term);
        assert_eq!(enter, 1, "constraint drift asks for event mode");
        abi::enter_event_mode::<C>(c);
        assert_eq!(
            abi::new_discrete_states::<C>(c, &mut info),
            fmi2Status::fmi2OK
        );
        assert_eq!(info.valuesOfContinuousStatesChanged, 1);
        let mut xs = [0.0; 2];
        abi::get_continuous_states::<C>(c, xs.as_mut_ptr(), 2);
        assert!(
            (xs[0] * xs[0] + xs[1] * xs[1] - 1.0).abs() <= 1e-11,
            "{xs:?}"
        );
        abi::free_instance::<C>(c);
    }
}

/// An FMI 3.0 Co-Simulation instance of the toy (no intermediate-update callback).
fn new3(event_mode: bool, early_return: bool) -> ffi3::fmi3Instance {
    let layout = Layout::new(&Toy, &FmuOptions::default());
    let token = CString::new(Layout3::new(&layout, &Toy, Form3::default()).token).unwrap();
    let name = CString::new("toy3").unwrap();
    // SAFETY: valid strings; no callbacks.
    let c = unsafe {
        abi3::instantiate_co_simulation::<M>(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            0,
            event_mode.into(),
            early_return.into(),
            std::ptr::null(),
            0,
            null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    c
}

/// `fmi3GetFloat64` of the FMI 3.0 variable that holds FMI 2.0's Real `vr2`.
fn get3(c: ffi3::fmi3Instance, vr2: u32) -> f64 {
    let layout = Layout::new(&Toy, &FmuOptions::default());
    let vr = Layout3::new(&layout, &Toy, Form3::default()).vr_of(vr2 as usize);
    let mut v = 0.0;
    // SAFETY: valid instance and buffers.
    assert_eq!(
        unsafe { abi3::get_float64::<M>(c, &vr, 1, &mut v, 1) },
        ffi3::fmi3Status::fmi3OK
    );
    v
}

/// FMI 3.0 Co-Simulation that nothing pauses (no intermediate-update callback; Event Mode
/// unused, or used without early return) takes FMI 2.0's step through `fmi3DoStep`: over 1 s
/// steps with bounces and sample hits inside, every step ends at its end point with
/// no flag set and the same state as FMI 2.0's, bit for bit; the stop inside a step is
/// `terminateSimulation` at FMI 2.0's `lastSuccessfulTime`, with `earlyReturn` only where the
/// importer allowed it.
#[test]
fn fmi3_steps_nothing_pauses_are_the_fmi2_steps() {
    let c2 = new(1);
    let mut reference = Vec::new();
    let last2;
    // SAFETY: `c2` is a live instance throughout.
    unsafe {
        abi::enter_initialization_mode::<M>(c2);
        abi::exit_initialization_mode::<M>(c2);
        let mut t = 0.0;
        while abi::do_step::<M>(c2, t, 1.0, 1) == fmi2Status::fmi2OK {
            t += 1.0;
            reference.push([get(c2, POS), get(c2, VEL), get(c2, XD)]);
        }
        let mut last = 0.0;
        abi::get_real_status::<M>(c2, fmi2LastSuccessfulTime, &mut last);
        last2 = last;
        reference.push([get(c2, POS), get(c2, VEL), get(c2, XD)]);
        abi::free_instance::<M>(c2);
    }
    // From height 1 at rest: impacts at t1 = sqrt(2/9.81) (speed v1 -> v1/2) and t2 = t1 +
    // v1/9.81 (v1/2 -> v1/4), both in the first step; the third, at t2 + v1/19.62 (v1/4 ->
    // v1/8 < 1), stops the run inside the second step.
    let t1 = (2.0f64 / 9.81).sqrt();
    let v1 = 9.81 * t1;
    let t2 = t1 + v1 / 9.81;
    let (dt, v) = (1.0 - t2, v1 / 4.0);
    assert_eq!(reference.len(), 2, "{reference:?}");
    assert!(
        (reference[0][0] - (v * dt - 4.905 * dt * dt)).abs() < 1e-6
            && (reference[0][1] - (v - 9.81 * dt)).abs() < 1e-6,
        "the state at t = 1 after two impacts: {reference:?}"
    );
    assert!((last2 - (t2 + v1 / 19.62)).abs() < 1e-6, "{last2}");
    for (event_mode, early_return) in [(false, false), (false, true), (true, false)] {
        let c = new3(event_mode, early_return);
        let what = format!("eventModeUsed = {event_mode}, earlyReturnAllowed = {early_return}");
        let mut got = Vec::new();
        // SAFETY: `c` is a live instance throughout; the output pointers are valid.
        unsafe {
            let ok = ffi3::fmi3Status::fmi3OK;
            assert_eq!(
                abi3::enter_initialization_mode::<M>(c, 0, 0.0, 0.0, 0, 0.0),
                ok
            );
            assert_eq!(abi3::exit_initialization_mode::<M>(c), ok);
            if event_mode {
                let (mut need, mut term, mut nom, mut val, mut next_def) = (1, 0, 0, 0, 0);
                let mut next = 0.0;
                while need != 0 {
                    assert_eq!(
                        abi3::update_discrete_states::<M>(
                            c,
                            &mut need,
                            &mut term,
                            &mut nom,
                            &mut val,
                            &mut next_def,
                            &mut next
                        ),
                        ok
                    );
                }
                assert_eq!(abi3::enter_step_mode::<M>(c), ok);
            }
            let mut t = 0.0;
            loop {
                let (mut ev, mut term, mut early) = (1, 1, 1);
                let mut last = f64::NAN;
                assert_eq!(
                    abi3::do_step::<M>(c, t, 1.0, 1, &mut ev, &mut term, &mut early, &mut last),
                    ok,
                    "{what}"
                );
                got.push([get3(c, POS), get3(c, VEL), get3(c, XD)]);
                assert_eq!(
                    ev, 0,
                    "{what}: eventHandlingNeeded is never set without a pause"
                );
                if term != 0 {
                    assert_eq!(last, last2, "{what}: the stop is FMI 2.0's");
                    assert_eq!(early != 0, early_return, "{what}: earlyReturn at the stop");
                    break;
                }
                assert_eq!((early, last), (0, t + 1.0), "{what}: the step's end point");
                t = last;
            }
            assert_eq!(got, reference, "{what}: the states are FMI 2.0's");
            // Stopped: the next step reports the stop again and does not move.
            let (mut ev, mut term, mut early, mut last) = (1, 0, 1, f64::NAN);
            assert_eq!(
                abi3::do_step::<M>(c, last2, 0.5, 1, &mut ev, &mut term, &mut early, &mut last),
                ok
            );
            assert_eq!((ev, term, early, last), (0, 1, 0, last2), "{what}");
            abi3::free_instance::<M>(c);
        }
    }
}
