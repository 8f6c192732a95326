//! Co-Simulation: a communication step advances the instance's persistent simulator with the
//! inputs held, locating events inside the step.
//!
//! - FMI 2.0 (`fmi2DoStep`): events are handled inside the step; a stop is `Discard`.
//! - FMI 3.0 (`fmi3DoStep`): the same step, by the same code (`advance_step`), when nothing
//!   pauses it (`Instance::do_step3`); or, when the importer uses Event Mode and allows early
//!   return, the step pauses at the first event instant (a guard crossing located to the
//!   event tolerance, a sample hit, an input change that fires a guard) and returns there
//!   with `eventHandlingNeeded`; the importer runs the event passes in Event Mode
//!   ([`update_discrete_states`](Instance::update_discrete_states)). With an
//!   intermediate-update callback the step pauses after each integrator step
//!   ([`StepProgress::Intermediate`]) so that the ABI can call it and the importer can ask for
//!   an early return. `lastSuccessfulTime` is always the time reached.

use drake_core::{Advance, Pause, Progress, System};

use super::{Failure, Instance, Outcome, Status};
use crate::fsm::Phase;

/// The FMI 3.0 Co-Simulation options of an instance (arguments of
/// `fmi3InstantiateCoSimulation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CoSimulationFlags {
    /// `eventModeUsed`: the importer handles events in Event Mode.
    pub event_mode: bool,
    /// `earlyReturnAllowed`: a step may end before its end point.
    pub early_return: bool,
    /// The importer gave an intermediate-update callback.
    pub intermediate_update: bool,
}

/// The importer's FMI 3.0 intermediate-update callback with its environment.
#[derive(Clone, Copy, Debug)]
pub struct IntermediateUpdate {
    /// The callback.
    pub callback: unsafe extern "C" fn(
        drake_fmi::fmi3::fmi3InstanceEnvironment,
        f64,
        u8,
        u8,
        u8,
        u8,
        *mut u8,
        *mut f64,
    ),
    /// `instanceEnvironment`.
    pub env: drake_fmi::fmi3::fmi3InstanceEnvironment,
}

/// The step in progress (FMI 3.0: resumed after each intermediate update).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct StepInProgress {
    target: f64,
    /// The importer moved the target (an early return it requested).
    early: bool,
}

/// How an FMI 3.0 step ended (the output arguments of `fmi3DoStep`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// `eventHandlingNeeded`: the step paused at an event instant at `last_time`.
    pub event: bool,
    /// `terminateSimulation`: the model stopped at `last_time`.
    pub terminate: bool,
    /// `earlyReturn`: the step ended before its end point.
    pub early: bool,
    /// `lastSuccessfulTime`.
    pub last_time: f64,
}

/// Where an FMI 3.0 step is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepProgress {
    /// The step is over.
    Done(StepOutcome),
    /// An integrator step was accepted at this time: the ABI calls the importer's
    /// intermediate-update callback, then [`Instance::continue_step`] or
    /// [`Instance::return_early`].
    Intermediate(f64),
}

impl<S: System + 'static> Instance<S> {
    /// The checks of a communication step from `tc` by `h`; returns its end point.
    ///
    /// - `tc` must be the instance's time (to a relative 1e-9: masters' communication points
    ///   differ by a few ulps).
    /// - With a stop time defined, a step past it is an error (FMI 2.0 section 2.1.6, FMI 3.0
    ///   `stopTimeDefined`); a target a hair past the stop time (within the tolerance) ends
    ///   on it.
    fn check_step(&self, tc: f64, h: f64) -> Outcome<f64> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(Failure::usage(format!(
                "communicationStepSize {h} must be finite and > 0"
            )));
        }
        let t = self.sim.time();
        let tol = 1e-9 * t.abs().max(1.0);
        if !tc.is_finite() || (tc - t).abs() > tol {
            return Err(Failure::usage(format!(
                "currentCommunicationPoint {tc} is not the instance's time {t}"
            )));
        }
        let target = tc + h;
        if let Some(stop) = self.past_stop_time(target) {
            return Err(Failure::usage(format!(
                "the step from {tc} to {target} ends past the stop time {stop} the importer defined (stopTimeDefined = true)"
            )));
        }
        Ok(match self.stop_time {
            Some(stop) if target > stop => stop.max(t),
            _ => target,
        })
    }

    /// A model error restores the state before the step (nothing computed is lost; the
    /// instance enters the Error phase and can be reset or restored).
    fn step_failed(&mut self, tc: f64, target: f64, e: drake_core::Error) -> Failure {
        let message = format!("the step from t = {tc} to {target}: {e}");
        match self.sim.restore(&self.good) {
            Ok(()) => Failure::model(message),
            Err(e2) => Failure::model(format!("{message}; restoring: {e2}")),
        }
    }

    /// `fmi2DoStep(tc, h)`: events inside the step are handled there; a sample hit within
    /// the hit tolerance of `tc + h` is taken at this step's end in every master (the
    /// simulator snaps the target onto it); a stop is `Discard` with `fmi2Terminated`.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Outcome {
        let target = self.check_step(tc, h)?;
        if self.stopped {
            self.phase = Phase::StepFailed;
            return Ok(Status::Discard);
        }
        match self.advance_step(tc, target)? {
            Advance::Reached => Ok(Status::Ok),
            Advance::Stopped(ts) => {
                self.model_stopped(ts);
                self.phase = Phase::StepFailed;
                Ok(Status::Discard)
            }
        }
    }

    /// The one step both versions share when nothing pauses it: the state saved for a
    /// failure, the inputs applied, the simulator advanced to `target` with the events inside
    /// handled there.
    fn advance_step(&mut self, tc: f64, target: f64) -> Outcome<Advance> {
        self.sim.snapshot_into(&mut self.good);
        self.sim
            .set_input(&self.u)
            .and_then(|()| self.sim.advance_to(target))
            .map_err(|e| self.step_failed(tc, target, e))
    }

    /// An event handler stopped the simulation at `ts`.
    fn model_stopped(&mut self, ts: f64) {
        self.stopped = true;
        self.log.debug("logEvents", || {
            format!("the model stopped the simulation at t = {ts}")
        });
    }

    /// Where an FMI 3.0 step of this instance pauses: at event instants in Event Mode with
    /// early return (or with clocks, so that the importer activates them), after each
    /// integrator step with an intermediate-update callback; nowhere otherwise.
    fn step_pause(&self) -> Pause {
        Pause {
            at_events: self.cs.event_mode && (self.cs.early_return || self.clocked()),
            after_steps: self.cs.intermediate_update,
        }
    }

    /// `fmi3DoStep(tc, h)`: when nothing pauses the step (`step_pause`
    /// is none: no intermediate-update callback, and no Event Mode with early return or
    /// clocks) it is FMI 2.0's step (`advance_step`) with FMI 3.0's
    /// outputs; otherwise the resumable step (`begin_step`,
    /// [`continue_step`](Self::continue_step)). Both advance the simulator the same way
    /// (`advance_to` is `advance_until` with no pause).
    pub fn do_step3(&mut self, tc: f64, h: f64) -> Outcome<StepProgress> {
        if self.step_pause() != Pause::default() {
            self.begin_step(tc, h)?;
            return self.continue_step();
        }
        let target = self.check_step(tc, h)?;
        self.check_no_event_pending()?;
        if self.stopped {
            return Ok(StepProgress::Done(StepOutcome {
                terminate: true,
                last_time: self.sim.time(),
                ..StepOutcome::default()
            }));
        }
        Ok(StepProgress::Done(match self.advance_step(tc, target)? {
            Advance::Reached => StepOutcome {
                last_time: self.sim.time(),
                ..StepOutcome::default()
            },
            Advance::Stopped(ts) => {
                self.model_stopped(ts);
                StepOutcome {
                    terminate: true,
                    early: self.cs.early_return && ts < target,
                    last_time: ts,
                    ..StepOutcome::default()
                }
            }
        }))
    }

    /// A step may not start while the last one's event awaits Event Mode.
    fn check_no_event_pending(&self) -> Outcome<()> {
        if self.event_pending {
            return Err(Failure::usage(format!(
                "the last step returned at an event at t = {} (eventHandlingNeeded = true): handle it in Event Mode (fmi3EnterEventMode) before the next step",
                self.sim.time()
            )));
        }
        Ok(())
    }

    /// Starts an FMI 3.0 step that may pause, from `tc` by `h` (the checks of
    /// [`do_step`](Self::do_step)); [`continue_step`](Self::continue_step) runs it.
    fn begin_step(&mut self, tc: f64, h: f64) -> Outcome<()> {
        let target = self.check_step(tc, h)?;
        self.check_no_event_pending()?;
        self.step = StepInProgress {
            target,
            early: false,
        };
        self.sim.snapshot_into(&mut self.good);
        if !self.stopped {
            let tc0 = self.sim.time();
            self.sim
                .set_input(&self.u)
                .map_err(|e| self.step_failed(tc0, target, e))?;
        }
        Ok(())
    }

    /// Runs the FMI 3.0 step started by `begin_step` until its end, an
    /// event instant (Event Mode with early return), a stop, or an accepted integrator step
    /// (with an intermediate-update callback).
    pub fn continue_step(&mut self) -> Outcome<StepProgress> {
        let target = self.step.target;
        let t0 = self.sim.time();
        if self.stopped {
            return Ok(StepProgress::Done(StepOutcome {
                terminate: true,
                last_time: t0,
                ..StepOutcome::default()
            }));
        }
        // With clocks the step pauses at the ticks too, so that the importer can activate
        // them in Event Mode; without early return, an event inside the step is handled here.
        let pause = self.step_pause();
        let progress = loop {
            match self.sim.advance_until(target, pause) {
                Ok(Progress::Event(te)) if te < target && !self.cs.early_return => {
                    if let Err(e) = self.handle_events_here() {
                        return Err(self.step_failed(t0, target, e));
                    }
                }
                Ok(p) => break p,
                Err(e) => return Err(self.step_failed(t0, target, e)),
            }
        };
        let t = self.sim.time();
        Ok(match progress {
            Progress::Reached => StepProgress::Done(StepOutcome {
                early: self.step.early,
                last_time: t,
                ..StepOutcome::default()
            }),
            Progress::Stopped(ts) => {
                self.model_stopped(ts);
                StepProgress::Done(StepOutcome {
                    terminate: true,
                    early: self.cs.early_return && ts < target,
                    last_time: ts,
                    ..StepOutcome::default()
                })
            }
            Progress::Event(te) => {
                self.event_pending = true;
                self.log.debug("logEvents", || {
                    format!("the step returns at an event at t = {te}")
                });
                StepProgress::Done(StepOutcome {
                    event: true,
                    early: te < target,
                    last_time: te,
                    ..StepOutcome::default()
                })
            }
            Progress::Stepped(ts) => StepProgress::Intermediate(ts),
        })
    }

    /// The passes of an event instant inside a step that cannot return early (a clock tick
    /// there passes without an activation).
    fn handle_events_here(&mut self) -> drake_core::Result<()> {
        let t = self.sim.time();
        self.log.debug("logEvents", || {
            format!("an event at t = {t} inside the step (early return not allowed) is handled in the step")
        });
        while self.sim.event_pass()?.need_more {}
        Ok(())
    }

    /// The importer asked for an early return at `t_request` in an intermediate update: the
    /// step ends now when `t_request` is not after the time reached, else it goes on to
    /// `t_request` (at most its end point).
    pub fn return_early(&mut self, t_request: f64) -> Outcome<StepProgress> {
        let t = self.sim.time();
        if t_request.is_nan() || t_request <= t {
            return Ok(StepProgress::Done(StepOutcome {
                early: true,
                last_time: t,
                ..StepOutcome::default()
            }));
        }
        if t_request < self.step.target {
            self.step.target = t_request;
            self.step.early = true;
        }
        self.continue_step()
    }
}
