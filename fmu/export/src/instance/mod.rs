//! One FMU instance: a [`Simulator`] that owns the system, plus what the FMI API adds around
//! it (the call-sequence phase, the values the master set, the experiment, the logger).
//!
//! The instance layer is the one layer under both ABIs ([`abi`](super::abi) for FMI 2.0,
//! [`abi3`](super::abi3) for FMI 3.0) and independent of their C types: the ABI functions
//! translate pointers, value references and statuses ([`Status`], version-neutral) and call
//! it; messages name no C function (the ABI prefixes the name of the call). The event
//! semantics are all core's ([`drake_core::analysis::events`]): Co-Simulation steps with
//! [`Simulator::advance_until`] (FMI 3.0 Event Mode: pausing at event instants, whose passes
//! run in Event Mode); Model Exchange runs one [`Simulator::event_pass`] per
//! `fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates` while the master integrates.
//!
//! - `values.rs`: get and set by variable (a `Slot`);
//! - `model_exchange.rs`: time, continuous states, derivatives, indicators, event mode;
//! - `co_simulation.rs`: a communication step (`fmi2DoStep`, `fmi3DoStep` with event mode,
//!   early return and intermediate updates);
//! - `clocks.rs`: FMI 3.0 clocks for sample times;
//! - `derivatives.rs`: directional and adjoint derivatives;
//! - `saved.rs`: FMU states.
//!
//! Everything here is safe Rust; the C pointers are handled in the ABIs.

mod clocks;
mod co_simulation;
mod derivatives;
pub mod log;
mod model_exchange;
mod saved;
mod values;

use std::os::raw::c_void;
use std::path::PathBuf;

use drake_core::{Recording, SimulationOptions, Simulator, SimulatorState, System};

use super::fsm::Phase;
use super::layout::Layout;
use super::layout3::Layout3;
use super::FmuOptions;

pub use co_simulation::{CoSimulationFlags, IntermediateUpdate, StepOutcome, StepProgress};
pub use drake_fmi::{Interface, Status};
pub use log::{c_string, LogCallback, Logger};
pub use model_exchange::EventUpdate;
pub use saved::Saved;
pub use values::{Slot, Slots};

/// Which FMI version's ABI created an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

/// A failed call: the status to return, the message to log, and the phase to enter
/// (`None`: the instance is unchanged).
#[derive(Debug)]
pub struct Failure {
    /// Status returned to the master.
    pub status: Status,
    /// Logged message.
    pub message: String,
    /// Phase entered, if any.
    pub enter: Option<Phase>,
}

impl Failure {
    /// A call the master should not have made (bad argument, wrong variable): an error,
    /// the instance is unchanged.
    pub fn usage(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Error,
            message: message.into(),
            enter: None,
        }
    }
    /// The model failed: an error, the instance enters the Error phase with its last good
    /// state (it can be reset or restored).
    pub fn model(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Error,
            message: message.into(),
            enter: Some(Phase::Error),
        }
    }
}

/// A call's result.
pub type Outcome<T = Status> = Result<T, Failure>;

const INSTANCE_MAGIC: u64 = 0x4452_414b_4546_4d55; // "DRAKEFMU"

/// Relative tolerance within which a time counts as the stop time (the same as a sample
/// hit's: masters' communication points differ by a few ulps).
const TIME_TOLERANCE: f64 = drake_core::analysis::events::HIT_RELATIVE_TOLERANCE;

/// One FMU instance of system `S`.
#[repr(C)]
pub struct Instance<S: System + 'static> {
    magic: u64,
    /// The logger.
    pub log: Logger,
    /// The interface.
    pub interface: Interface,
    /// The FMI version of the ABI that created the instance.
    pub version: Version,
    /// The call-sequence state.
    pub phase: Phase,
    /// The variable table.
    pub layout: Layout,
    /// The FMI 3.0 variable table (value references across types, the independent variable,
    /// clocks), for an instance of the FMI 3.0 ABI.
    pub layout3: Option<Layout3>,
    /// FMI 3.0 Co-Simulation: event mode, early return and intermediate updates.
    pub cs: CoSimulationFlags,
    /// FMI 3.0 Co-Simulation: the importer's intermediate-update callback.
    pub intermediate_update: Option<IntermediateUpdate>,
    options: FmuOptions,
    /// The resources folder, if the master gave a `file:` URI.
    pub resources: Option<PathBuf>,
    /// The simulator, which owns the system, the time, the state and the event memory.
    sim: Simulator<S>,
    /// The inputs as the master set them (Co-Simulation applies them at the next step).
    u: Vec<f64>,
    /// Parameter values (to skip unchanged sets and to save).
    params: Vec<f64>,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    // Scratch.
    y: Vec<f64>,
    xdot: Vec<f64>,
    z: Vec<f64>,
    /// Co-Simulation: the state before the current step, restored when it fails.
    good: SimulatorState,
    /// The model asked to stop (terminateSimulation; FMI 2.0 CS: fmi2Terminated).
    stopped: bool,
    /// FMI 3.0 Co-Simulation in Event Mode: a step paused at an event instant whose passes
    /// have not run yet (the importer must enter Event Mode).
    event_pending: bool,
    /// The communication step in progress (resumed after an intermediate update).
    step: co_simulation::StepInProgress,
    /// FMI 3.0 clocks activated by the importer at this event instant (bit `j`: rate `j`).
    clocks_active: u64,
    /// FMI 3.0 clocks: the discrete states before their last update (`previous`).
    previous: Vec<f64>,
    /// Scratch: the discrete states before an event pass.
    xd_before: Vec<f64>,
}

impl<S: System + 'static> Drop for Instance<S> {
    fn drop(&mut self) {
        self.magic = 0;
    }
}

impl<S: System + 'static> Instance<S> {
    /// A new instance in the Instantiated phase with the start values of `layout`.
    pub fn new(
        sys: S,
        layout: Layout,
        options: FmuOptions,
        interface: Interface,
        log: Logger,
    ) -> Result<Box<Self>, String> {
        let params = layout.parameters.iter().map(|p| p.value).collect();
        let opts = sim_options(&options, None);
        let sim = Simulator::new(sys, 0.0, Some(&layout.x0), opts).map_err(|e| e.to_string())?;
        Ok(Box::new(Instance {
            magic: INSTANCE_MAGIC,
            log,
            interface,
            version: Version::Fmi2,
            layout3: None,
            cs: CoSimulationFlags::default(),
            intermediate_update: None,
            event_pending: false,
            step: co_simulation::StepInProgress::default(),
            clocks_active: 0,
            previous: layout.x0[..layout.nd].to_vec(),
            xd_before: vec![0.0; layout.nd],
            phase: Phase::Instantiated,
            options,
            resources: None,
            good: sim.snapshot(),
            sim,
            u: vec![0.0; layout.nu],
            params,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            y: vec![0.0; layout.ny],
            xdot: vec![0.0; layout.nc],
            z: vec![0.0; layout.nz],
            stopped: false,
            layout,
        }))
    }

    /// Whether `ptr` points at an instance (best effort: checks the magic number).
    ///
    /// # Safety
    /// `ptr` must be NULL or point at readable memory of at least 8 bytes.
    pub unsafe fn check_magic(ptr: *const c_void) -> bool {
        // SAFETY: guaranteed by the caller; `magic` is the first field of a repr(C) struct.
        !ptr.is_null() && unsafe { *(ptr as *const u64) } == INSTANCE_MAGIC
    }

    fn name(&self) -> &str {
        &self.layout.model_name
    }

    /// The model's identity a saved state must match: the GUID (FMI 2.0) or the
    /// instantiation token (FMI 3.0).
    pub fn token(&self) -> &str {
        match &self.layout3 {
            Some(l3) => &l3.token,
            None => &self.layout.guid,
        }
    }

    /// Whether the experiment has not started yet (Instantiated or Initialization Mode),
    /// where FMI 3.0 dependency queries give the initial dependencies.
    pub fn before_run(&self) -> bool {
        matches!(self.phase, Phase::Instantiated | Phase::InitializationMode)
    }

    /// The time reached (Co-Simulation: lastSuccessfulTime).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Whether the model stopped the simulation.
    pub fn stopped(&self) -> bool {
        self.stopped
    }

    /// The stop time, when one is defined and `t` lies past it (beyond the relative
    /// [`TIME_TOLERANCE`] within which a time counts as the stop time).
    fn past_stop_time(&self, t: f64) -> Option<f64> {
        let stop = self.stop_time?;
        (t > stop + TIME_TOLERANCE * stop.abs().max(1.0)).then_some(stop)
    }

    // ---------------------------------------------------------------------------------------
    // Life cycle

    /// The experiment (`fmi2SetupExperiment`; the arguments of `fmi3EnterInitializationMode`).
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Outcome {
        if !start.is_finite() {
            return Err(Failure::usage(format!("startTime {start} is not finite")));
        }
        if let Some(tol) = tolerance {
            if !(tol > 0.0 && tol.is_finite()) {
                return Err(Failure::usage(format!(
                    "tolerance {tol} must be finite and > 0"
                )));
            }
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return Err(Failure::usage(format!(
                    "stopTime {stop} is before startTime {start}"
                )));
            }
        }
        self.sim
            .set_options(sim_options(&self.options, tolerance))
            .map_err(|e| Failure::usage(e.to_string()))?;
        self.tolerance = tolerance;
        self.start_time = start;
        self.stop_time = stop;
        self.sim
            .set_time(start)
            .map_err(|e| Failure::usage(e.to_string()))?;
        Ok(Status::Ok)
    }

    /// Enters Initialization Mode.
    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.phase = Phase::InitializationMode;
        Ok(Status::Ok)
    }

    /// Exits Initialization Mode: the run starts at the start time from the start values.
    /// ME (and FMI 3.0 CS with event mode) enters Event Mode for the initial event iteration;
    /// CS without event mode processes the initial events and sample hits at the start time.
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        let fail = |e: drake_core::Error| Failure::model(format!("initialization failed: {e}"));
        let x0 = self.sim.state().to_vec();
        self.sim.reset(self.start_time, Some(&x0)).map_err(fail)?;
        self.event_pending = false;
        match self.interface {
            Interface::ModelExchange => {
                self.sim.set_input_unchecked(&self.u);
                self.sim.begin_events(true);
                self.phase = Phase::EventMode;
            }
            Interface::CoSimulation if self.cs.event_mode => {
                self.sim.set_input_unchecked(&self.u);
                self.sim.begin_events(true);
                self.phase = Phase::EventMode;
            }
            Interface::CoSimulation => {
                self.sim.set_input(&self.u).map_err(fail)?;
                let adv = self
                    .sim
                    .advance_to(self.start_time)
                    .map_err(|e| Failure::model(format!("initial events failed: {e}")))?;
                self.stopped = matches!(adv, drake_core::Advance::Stopped(_));
                self.phase = Phase::StepComplete;
            }
        }
        Ok(Status::Ok)
    }

    /// Terminates the run.
    pub fn terminate(&mut self) -> Outcome {
        self.phase = Phase::Terminated;
        Ok(Status::Ok)
    }

    /// Resets: back to Instantiated with the start values and default parameters.
    pub fn reset(&mut self) -> Outcome {
        let defaults: Vec<f64> = self.layout.parameters.iter().map(|p| p.value).collect();
        for (i, &v) in defaults.iter().enumerate() {
            if self.params[i].to_bits() != v.to_bits() {
                self.sim
                    .set_parameter(i, v)
                    .map_err(|e| Failure::model(format!("resetting parameter {i}: {e}")))?;
            }
        }
        self.params = defaults;
        self.u.fill(0.0);
        self.sim.set_input_unchecked(&self.u);
        self.sim
            .set_options(sim_options(&self.options, None))
            .and_then(|()| self.sim.reset(0.0, Some(&self.layout.x0)))
            .map_err(|e| Failure::model(e.to_string()))?;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.stopped = false;
        self.event_pending = false;
        self.clocks_active = 0;
        self.previous
            .copy_from_slice(&self.layout.x0[..self.layout.nd]);
        self.phase = Phase::Instantiated;
        Ok(Status::Ok)
    }
}

/// The simulator options of an instance: the export's, with `rtol = atol` = the master's
/// tolerance when it defines one, and no recording.
fn sim_options(options: &FmuOptions, tolerance: Option<f64>) -> SimulationOptions {
    let mut o = options.simulation.clone();
    if let Some(tol) = tolerance {
        o.rtol = tol;
        o.atol = tol;
    }
    o.recording = Recording::Off;
    o
}
