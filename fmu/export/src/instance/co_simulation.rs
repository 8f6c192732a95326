//! Co-Simulation: `fmi2DoStep` advances the instance's persistent simulator over the
//! communication step with the inputs held, locating events inside the step.

use drake_core::{Advance, System};

use super::{Failure, Instance, Outcome};
use crate::ffi::*;
use crate::fsm::Phase;

impl<S: System + 'static> Instance<S> {
    /// `fmi2DoStep(tc, h)`.
    ///
    /// - `tc` must be the instance's time (to a relative 1e-9: masters' communication points
    ///   differ by a few ulps).
    /// - With a stop time defined, a step past it is an error (FMI 2.0 section 2.1.6).
    /// - A sample hit within the hit tolerance of `tc + h` is taken at this step's end in
    ///   every master (the simulator snaps the target onto it).
    /// - A model error restores the state before the step (nothing computed is lost; the
    ///   instance enters the Error phase and can be reset or restored).
    pub fn do_step(&mut self, tc: f64, h: f64) -> Outcome {
        if !(h > 0.0 && h.is_finite()) {
            return Err(Failure::usage(format!(
                "fmi2DoStep: communicationStepSize {h} must be finite and > 0"
            )));
        }
        let t = self.sim.time();
        let tol = 1e-9 * t.abs().max(1.0);
        if !tc.is_finite() || (tc - t).abs() > tol {
            return Err(Failure::usage(format!(
                "fmi2DoStep: currentCommunicationPoint {tc} is not the instance's time {t}"
            )));
        }
        let target = tc + h;
        if let Some(stop) = self.past_stop_time(target) {
            return Err(Failure::usage(format!(
                "fmi2DoStep: the step from {tc} to {target} ends past the stop time {stop} set by fmi2SetupExperiment (stopTimeDefined = fmi2True)"
            )));
        }
        if self.stopped {
            self.phase = Phase::StepFailed;
            return Ok(fmi2Status::fmi2Discard);
        }
        // A target a hair past the stop time (within the tolerance) ends on it.
        let target = match self.stop_time {
            Some(stop) if target > stop => stop.max(t),
            _ => target,
        };
        self.sim.snapshot_into(&mut self.good);
        let result = self
            .sim
            .set_input(&self.u)
            .and_then(|()| self.sim.advance_to(target));
        match result {
            Ok(Advance::Reached) => Ok(fmi2Status::fmi2OK),
            Ok(Advance::Stopped(ts)) => {
                self.stopped = true;
                self.phase = Phase::StepFailed;
                self.log.debug("logEvents", || {
                    format!("the model stopped the simulation at t = {ts}")
                });
                Ok(fmi2Status::fmi2Discard)
            }
            Err(e) => {
                let message = format!("fmi2DoStep from t = {tc} to {target}: {e}");
                self.sim
                    .restore(&self.good)
                    .map_err(|e2| Failure::model(format!("{message}; restoring: {e2}")))?;
                Err(Failure::model(message))
            }
        }
    }
}
