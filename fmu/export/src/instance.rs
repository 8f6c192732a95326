//! One FMU instance: the values, the Model Exchange event logic, the Co-Simulation stepping
//! (the core [`Simulator`] inside `fmi2DoStep`), directional derivatives and saved states.
//!
//! Everything here is safe Rust; the C pointers are handled in [`abi`](super::abi).

use std::ffi::CString;
use std::os::raw::{c_int, c_void};
use std::path::PathBuf;
use std::ptr::NonNull;

use drake_core::{Advance, Recording, SimulationOptions, Simulator, System};

use super::ffi::*;
use super::fsm::Phase;
use super::layout::{Causality, Layout, Role, Variability, Variable};
use super::shared::Shared;
use super::state::{Reader, Writer};
use super::FmuOptions;

/// Which interface an instance was created for.
pub use drake_fmi::Interface;

/// A failed call: the status to return, the message to log, and the phase to enter
/// (`None`: the instance is unchanged).
#[derive(Debug)]
pub struct Failure {
    /// Status returned to the master.
    pub status: fmi2Status,
    /// Logged message.
    pub message: String,
    /// Phase entered, if any.
    pub enter: Option<Phase>,
}

impl Failure {
    /// A call the master should not have made (bad argument, wrong variable): `fmi2Error`,
    /// the instance is unchanged.
    pub fn usage(message: impl Into<String>) -> Self {
        Failure {
            status: fmi2Status::fmi2Error,
            message: message.into(),
            enter: None,
        }
    }
    /// The model failed: `fmi2Error`, the instance enters the Error phase with its last good
    /// state (it can be reset or restored).
    pub fn model(message: impl Into<String>) -> Self {
        Failure {
            status: fmi2Status::fmi2Error,
            message: message.into(),
            enter: Some(Phase::Error),
        }
    }
}

/// A call's result.
pub type Outcome<T = fmi2Status> = Result<T, Failure>;

/// The master's logger.
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    /// Whether debug messages (events, steps) are logged.
    pub debug: bool,
}

impl Logger {
    /// A logger calling `callback` (may be None) with `env`.
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        debug: bool,
    ) -> Self {
        Logger {
            callback,
            env,
            instance_name: c_string(instance_name),
            debug,
        }
    }

    /// Logs `message` with `status` under `category`.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if let Some(cb) = self.callback {
            let category = c_string(category);
            let message = c_string(message);
            // SAFETY: the callback is the master's fmi2CallbackLogger; it is called with the
            // format "%s" and exactly one variadic argument, a valid NUL-terminated string, so
            // the master's printf-style formatting reads only what we pass.
            unsafe {
                cb(
                    self.env,
                    self.instance_name.as_ptr(),
                    status as c_int,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            }
        }
    }

    /// Logs a debug message (only when debug logging is on).
    pub fn debug(&self, category: &str, message: impl FnOnce() -> String) {
        if self.debug {
            self.log(fmi2Status::fmi2OK, category, &message());
        }
    }
}

/// A C string from any text (interior NULs become spaces).
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// What the next event pass of Model Exchange looks for.
#[derive(Clone, Debug, PartialEq)]
enum Pending {
    /// The initial event iteration: indicators `< 0` fire (as in the simulator).
    Initial,
    /// Indicators that went from `> 0` (at the last step or event) to `<= 0`.
    Crossings,
    /// The handler asked to iterate: indicators `<= 0` fire.
    Iterate,
    /// A discrete update made guards true: those that went from `> 0` to `<= 0` across it.
    AfterUpdate(Vec<f64>),
}

const INSTANCE_MAGIC: u64 = 0x4452_414b_4546_4d55; // "DRAKEFMU"
const MAX_EVENT_PASSES: usize = 100;

/// One FMU instance of system `S`.
#[repr(C)]
pub struct Instance<S: System + 'static> {
    magic: u64,
    /// The logger.
    pub log: Logger,
    /// The interface.
    pub interface: Interface,
    /// The call-sequence state.
    pub phase: Phase,
    /// The variable table.
    pub layout: Layout,
    options: FmuOptions,
    /// The system, owned through a raw pointer because `sim` borrows it (see `Drop`).
    sys: NonNull<Shared<S>>,
    /// The resources folder, if the master gave a `file:` URI.
    pub resources: Option<PathBuf>,
    t: f64,
    x: Vec<f64>,
    u: Vec<f64>,
    params: Vec<f64>,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    // Model Exchange.
    z_prev: Vec<f64>,
    pending: Pending,
    passes: usize,
    next_k: Vec<i64>,
    // Scratch.
    y: Vec<f64>,
    xdot: Vec<f64>,
    z: Vec<f64>,
    // Co-Simulation.
    sim: Option<Simulator<'static, Shared<S>>>,
    good_x: Vec<f64>,
    good_u: Vec<f64>,
    /// The model asked to stop (ME: terminateSimulation; CS: fmi2Terminated).
    stopped: bool,
}

impl<S: System + 'static> Drop for Instance<S> {
    fn drop(&mut self) {
        self.magic = 0;
        // The simulator borrows the system: it goes first.
        self.sim = None;
        // SAFETY: `sys` came from Box::into_raw in `new`, is freed only here, and no borrow of
        // it outlives this point (the simulator was dropped above).
        unsafe { drop(Box::from_raw(self.sys.as_ptr())) };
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
    ) -> Box<Self> {
        let n = layout.n();
        let params = layout.parameters.iter().map(|p| p.value).collect();
        let sys = NonNull::from(Box::leak(Box::new(Shared::new(sys))));
        let mut inst = Box::new(Instance {
            magic: INSTANCE_MAGIC,
            log,
            interface,
            phase: Phase::Instantiated,
            options,
            sys,
            resources: None,
            t: 0.0,
            x: vec![0.0; n],
            u: vec![0.0; layout.nu],
            params,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            z_prev: vec![0.0; layout.nz],
            pending: Pending::Initial,
            passes: 0,
            next_k: vec![0; layout.sample_times.len()],
            y: vec![0.0; layout.ny],
            xdot: vec![0.0; layout.nc],
            z: vec![0.0; layout.nz],
            sim: None,
            good_x: vec![0.0; n],
            good_u: vec![0.0; layout.nu],
            stopped: false,
            layout,
        });
        inst.x.copy_from_slice(&inst.layout.x0);
        inst
    }

    /// Whether `ptr` points at an instance (best effort: checks the magic number).
    ///
    /// # Safety
    /// `ptr` must be NULL or point at readable memory of at least 8 bytes.
    pub unsafe fn check_magic(ptr: *const c_void) -> bool {
        // SAFETY: guaranteed by the caller; `magic` is the first field of a repr(C) struct.
        !ptr.is_null() && unsafe { *(ptr as *const u64) } == INSTANCE_MAGIC
    }

    fn sys(&self) -> &'static Shared<S> {
        // SAFETY: the box lives until `Drop`, which first drops the only holder of a
        // 'static borrow (the simulator); shared references only, never `&mut`.
        unsafe { &*self.sys.as_ptr() }
    }

    fn name(&self) -> &str {
        &self.layout.model_name
    }

    // ---------------------------------------------------------------------------------------
    // Life cycle

    /// `fmi2SetupExperiment`.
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
        self.tolerance = tolerance;
        self.start_time = start;
        self.stop_time = stop;
        self.t = start;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.phase = Phase::InitializationMode;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2ExitInitializationMode`: ME enters Event Mode for the initial event iteration; CS
    /// starts the simulator and runs the initial events and sample hits at the start time.
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        match self.interface {
            Interface::ModelExchange => {
                self.reset_sample_hits();
                self.pending = Pending::Initial;
                self.passes = 0;
                self.phase = Phase::EventMode;
            }
            Interface::CoSimulation => {
                let mut sim = Simulator::new(self.sys(), self.t, Some(&self.x), self.sim_options())
                    .map_err(|e| Failure::model(format!("initialization failed: {e}")))?;
                sim.set_input(&self.u)
                    .map_err(|e| Failure::model(format!("initialization failed: {e}")))?;
                let adv = sim
                    .advance_to(self.t)
                    .map_err(|e| Failure::model(format!("initial events failed: {e}")))?;
                self.stopped = matches!(adv, Advance::Stopped(_));
                self.x.copy_from_slice(sim.state());
                self.sim = Some(sim);
                self.phase = Phase::StepComplete;
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Outcome {
        self.phase = Phase::Terminated;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2Reset`: back to Instantiated with the start values and default parameters.
    pub fn reset(&mut self) -> Outcome {
        self.sim = None;
        let defaults: Vec<f64> = self.layout.parameters.iter().map(|p| p.value).collect();
        for (i, &v) in defaults.iter().enumerate() {
            if self.params[i].to_bits() != v.to_bits() {
                self.sys()
                    .set_parameter_shared(i, v)
                    .map_err(|e| Failure::model(format!("resetting parameter {i}: {e}")))?;
            }
        }
        self.params = defaults;
        self.x.copy_from_slice(&self.layout.x0);
        self.u.fill(0.0);
        self.t = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.stopped = false;
        self.pending = Pending::Initial;
        self.passes = 0;
        self.phase = Phase::Instantiated;
        Ok(fmi2Status::fmi2OK)
    }

    fn sim_options(&self) -> SimulationOptions {
        let mut o = self.options.simulation.clone();
        if let Some(tol) = self.tolerance {
            o.rtol = tol;
            o.atol = tol;
        }
        o.recording = Recording::Off;
        o
    }

    // ---------------------------------------------------------------------------------------
    // Values

    /// The variable index of Real value reference `vr`.
    fn real_index(&self, vr: u32, what: &str) -> Outcome<usize> {
        self.layout.real_vrs.get(vr as usize).copied().ok_or_else(|| {
            Failure::usage(format!(
                "{what}: value reference {vr} is not a Real variable of {} (Real value references are 0..{})",
                self.name(),
                self.layout.real_vrs.len()
            ))
        })
    }

    /// The variable index of Integer value reference `vr`.
    fn integer_index(&self, vr: u32, what: &str) -> Outcome<usize> {
        self.layout.integer_vrs.get(vr as usize).copied().ok_or_else(|| {
            Failure::usage(format!(
                "{what}: value reference {vr} is not an Integer variable of {} (Integer value references are 0..{})",
                self.name(),
                self.layout.integer_vrs.len()
            ))
        })
    }

    fn real_var(&self, vr: u32, what: &str) -> Outcome<&Variable> {
        Ok(&self.layout.variables[self.real_index(vr, what)?])
    }

    fn compute_outputs(&mut self) -> Outcome<()> {
        let sys = self.sys();
        sys.output(self.t, &self.x, &self.u, &mut self.y)
            .map_err(|e| Failure::model(format!("output: {e}")))?;
        if let Some(i) = self.y.iter().position(|v| !v.is_finite()) {
            return Err(Failure::model(format!(
                "output {i} ({}) is {} at t = {}",
                self.out_name(i),
                self.y[i],
                self.t
            )));
        }
        Ok(())
    }

    fn out_name(&self, i: usize) -> String {
        self.layout
            .variables
            .iter()
            .find(|v| v.role == Role::Output(i))
            .map(|v| v.name.clone())
            .unwrap_or_default()
    }

    fn compute_derivatives(&mut self) -> Outcome<()> {
        if self.layout.nc == 0 {
            return Ok(());
        }
        let sys = self.sys();
        sys.dynamics(self.t, &self.x, &self.u, &mut self.xdot)
            .map_err(|e| Failure::model(format!("dynamics: {e}")))?;
        if let Some(i) = self.xdot.iter().position(|v| !v.is_finite()) {
            return Err(Failure::model(format!(
                "derivative of continuous state {i} is {} at t = {}",
                self.xdot[i], self.t
            )));
        }
        Ok(())
    }

    fn compute_indicators(&mut self) -> Outcome<()> {
        if self.layout.nz == 0 {
            return Ok(());
        }
        let sys = self.sys();
        sys.zero_crossings(self.t, &self.x, &self.u, &mut self.z)
            .map_err(|e| Failure::model(format!("zero crossings: {e}")))?;
        if let Some(i) = self.z.iter().position(|v| !v.is_finite()) {
            return Err(Failure::model(format!(
                "event indicator {i} is {} at t = {}",
                self.z[i], self.t
            )));
        }
        Ok(())
    }

    fn value_of(&self, role: Role) -> f64 {
        match role {
            Role::Input(i) => self.u[i],
            Role::Output(i) => self.y[i],
            Role::ContinuousState(i) | Role::DiscreteState(i) => self.x[i],
            Role::Derivative(i) => self.xdot[i],
            Role::Parameter(i) => self.params[i],
        }
    }

    /// Checks the value references (no allocation) and computes what they need.
    fn prepare_get(&mut self, vrs: &[u32], integer: bool, what: &str) -> Outcome<()> {
        let (mut need_y, mut need_dx) = (false, false);
        for &vr in vrs {
            let k = if integer {
                self.integer_index(vr, what)?
            } else {
                self.real_index(vr, what)?
            };
            match self.layout.variables[k].role {
                Role::Output(_) => need_y = true,
                Role::Derivative(_) => need_dx = true,
                _ => {}
            }
        }
        if need_y {
            self.compute_outputs()?;
        }
        if need_dx {
            self.compute_derivatives()?;
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Outcome {
        self.prepare_get(vrs, false, "fmi2GetReal")?;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            let k = self.layout.real_vrs[vr as usize];
            *out = self.value_of(self.layout.variables[k].role);
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Outcome {
        self.prepare_get(vrs, true, "fmi2GetInteger")?;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            let k = self.layout.integer_vrs[vr as usize];
            *out = self.value_of(self.layout.variables[k].role).round() as i32;
        }
        Ok(fmi2Status::fmi2OK)
    }

    fn check_settable(&self, v: &Variable, value: f64, call: &str) -> Outcome<()> {
        let before_init = matches!(self.phase, Phase::Instantiated | Phase::InitializationMode);
        let ok = match v.causality {
            Causality::Input => true,
            Causality::Parameter => {
                before_init
                    || (v.variability == Variability::Tunable
                        && matches!(self.phase, Phase::EventMode | Phase::StepComplete))
            }
            Causality::Local => {
                before_init && matches!(v.role, Role::ContinuousState(_) | Role::DiscreteState(_))
            }
            Causality::Output => false,
        };
        if !ok {
            let why = match (v.causality, v.role) {
                (Causality::Output, _) | (_, Role::Derivative(_)) => {
                    "it is calculated by the model".to_string()
                }
                (Causality::Parameter, _) if v.variability == Variability::Fixed => {
                    "a fixed parameter can be set only before fmi2ExitInitializationMode".into()
                }
                (Causality::Parameter, _) => {
                    "a tunable parameter can be set only in Event Mode or between steps".into()
                }
                _ => "a state's start value can be set only before fmi2ExitInitializationMode (in Continuous-Time Mode use fmi2SetContinuousStates)".into(),
            };
            return Err(Failure::usage(format!(
                "{call}: cannot set '{}' in state {}: {why}",
                v.name, self.phase
            )));
        }
        if value.is_nan() || (v.causality != Causality::Parameter && !value.is_finite()) {
            return Err(Failure::usage(format!(
                "{call}: value {value} for '{}' is not finite; the value is unchanged",
                v.name
            )));
        }
        Ok(())
    }

    fn set_value(&mut self, k: usize, value: f64) -> Outcome<()> {
        match self.layout.variables[k].role {
            Role::Input(i) => self.u[i] = value,
            Role::ContinuousState(i) | Role::DiscreteState(i) => self.x[i] = value,
            Role::Parameter(i) => {
                if self.params[i].to_bits() != value.to_bits() {
                    self.sys().set_parameter_shared(i, value).map_err(|e| {
                        Failure::usage(format!(
                            "setting parameter '{}': {e}",
                            self.layout.variables[k].name
                        ))
                    })?;
                    self.params[i] = value;
                    if let Some(sim) = self.sim.as_mut() {
                        // The integrator restarts with the new parameter value.
                        let _ = sim.state_mut();
                    }
                }
            }
            Role::Output(_) | Role::Derivative(_) => unreachable!("checked by check_settable"),
        }
        Ok(())
    }

    /// `fmi2SetReal`: every value is checked before any is set.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        for (&vr, &val) in vrs.iter().zip(values) {
            let k = self.real_index(vr, "fmi2SetReal")?;
            self.check_settable(&self.layout.variables[k], val, "fmi2SetReal")?;
        }
        for (&vr, &val) in vrs.iter().zip(values) {
            self.set_value(self.layout.real_vrs[vr as usize], val)?;
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Outcome {
        for (&vr, &val) in vrs.iter().zip(values) {
            let k = self.integer_index(vr, "fmi2SetInteger")?;
            self.check_settable(&self.layout.variables[k], val as f64, "fmi2SetInteger")?;
        }
        for (&vr, &val) in vrs.iter().zip(values) {
            self.set_value(self.layout.integer_vrs[vr as usize], val as f64)?;
        }
        Ok(fmi2Status::fmi2OK)
    }

    // ---------------------------------------------------------------------------------------
    // Model Exchange

    fn reset_sample_hits(&mut self) {
        let t = self.t;
        for (k, r) in self.next_k.iter_mut().zip(&self.layout.sample_times) {
            *k = r.first_hit_at_or_after(t);
        }
    }

    fn next_event_time(&self) -> Option<f64> {
        self.layout
            .sample_times
            .iter()
            .zip(&self.next_k)
            .map(|(r, &k)| r.hit(k))
            .fold(None, |acc: Option<f64>, t| {
                Some(acc.map_or(t, |a| a.min(t)))
            })
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, t: f64) -> Outcome {
        if !t.is_finite() {
            return Err(Failure::usage(format!(
                "fmi2SetTime: time {t} is not finite"
            )));
        }
        self.t = t;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Outcome {
        self.check_nx(x.len(), "fmi2SetContinuousStates")?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Failure::usage(format!(
                "fmi2SetContinuousStates: element {i} is {}; the states are unchanged",
                x[i]
            )));
        }
        let nd = self.layout.nd;
        self.x[nd..].copy_from_slice(x);
        Ok(fmi2Status::fmi2OK)
    }

    fn check_nx(&self, nx: usize, call: &str) -> Outcome<()> {
        if nx != self.layout.nc {
            return Err(Failure::usage(format!(
                "{call}: nx = {nx}, but {} has {} continuous states",
                self.name(),
                self.layout.nc
            )));
        }
        Ok(())
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Outcome {
        self.check_nx(x.len(), "fmi2GetContinuousStates")?;
        x.copy_from_slice(&self.x[self.layout.nd..]);
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetNominalsOfContinuousStates`.
    pub fn get_nominals(&mut self, x: &mut [f64]) -> Outcome {
        self.check_nx(x.len(), "fmi2GetNominalsOfContinuousStates")?;
        x.fill(1.0);
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetDerivatives`.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Outcome {
        self.check_nx(dx.len(), "fmi2GetDerivatives")?;
        self.compute_derivatives()?;
        dx.copy_from_slice(&self.xdot);
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetEventIndicators`.
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Outcome {
        if z.len() != self.layout.nz {
            return Err(Failure::usage(format!(
                "fmi2GetEventIndicators: ni = {}, but {} has {} event indicators",
                z.len(),
                self.name(),
                self.layout.nz
            )));
        }
        self.compute_indicators()?;
        z.copy_from_slice(&self.z);
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Outcome {
        if self.phase != Phase::EventMode {
            self.pending = Pending::Crossings;
            self.passes = 0;
        }
        self.phase = Phase::EventMode;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Outcome {
        self.phase = Phase::ContinuousTimeMode;
        self.pending = Pending::Crossings;
        self.passes = 0;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2CompletedIntegratorStep`: remembers the indicators of the accepted step (except
    /// those that crossed, which the coming event handles) and asks for Event Mode when one
    /// crossed from `> 0` to `<= 0`.
    pub fn completed_integrator_step(&mut self) -> Outcome<(bool, bool)> {
        let drift = self.constraint_residual()? > self.options.simulation.constraint_tolerance;
        if self.layout.nz == 0 {
            return Ok((drift, self.stopped));
        }
        self.compute_indicators()?;
        let mut crossed = false;
        for i in 0..self.layout.nz {
            if self.z_prev[i] > 0.0 && self.z[i] <= 0.0 {
                crossed = true;
            } else {
                self.z_prev[i] = self.z[i];
            }
        }
        Ok((crossed || drift, self.stopped))
    }

    /// `|phi(x)|` when the system has state constraints and projection is enabled, else 0.
    fn constraint_residual(&mut self) -> Outcome<f64> {
        let m = self.sys().num_constraints();
        if m == 0 || !self.options.simulation.project_constraints {
            return Ok(0.0);
        }
        let mut phi = vec![0.0; m];
        self.sys()
            .constraints(&self.x, &mut phi)
            .map_err(|e| Failure::model(format!("state constraints: {e}")))?;
        Ok(phi.iter().map(|p| p * p).sum::<f64>().sqrt())
    }

    /// Gauss-Newton projection of `x_c` onto `phi(x) = 0` (as the core simulator does after
    /// its steps); returns whether `x_c` changed.
    fn project(&mut self) -> Outcome<bool> {
        let tol = self.options.simulation.constraint_tolerance;
        if self.constraint_residual()? <= tol {
            return Ok(false);
        }
        let sys = self.sys();
        let (nd, nc, m) = (self.layout.nd, self.layout.nc, sys.num_constraints());
        let err = |e: drake_core::Error| Failure::model(format!("constraint projection: {e}"));
        let (mut phi, mut phi2) = (vec![0.0; m], vec![0.0; m]);
        for _ in 0..20 {
            sys.constraints(&self.x, &mut phi).map_err(err)?;
            let norm = phi.iter().map(|p| p * p).sum::<f64>().sqrt();
            if norm <= tol {
                return Ok(true);
            }
            let mut j = nalgebra::DMatrix::<f64>::zeros(m, nc);
            let mut x2 = self.x.clone();
            for c in 0..nc {
                let xi = self.x[nd + c];
                let h = f64::EPSILON.cbrt() * xi.abs().max(1.0);
                x2[nd + c] = xi + h;
                sys.constraints(&x2, &mut phi2).map_err(err)?;
                let plus = phi2.clone();
                x2[nd + c] = xi - h;
                sys.constraints(&x2, &mut phi2).map_err(err)?;
                x2[nd + c] = xi;
                for r in 0..m {
                    j[(r, c)] = (plus[r] - phi2[r]) / (2.0 * h);
                }
            }
            let Some(l) = (&j * j.transpose()).cholesky() else {
                return Err(Failure::model(format!(
                    "state constraints cannot be satisfied at t = {} (|phi| = {norm:e})",
                    self.t
                )));
            };
            let dx = j.transpose() * l.solve(&nalgebra::DVector::from_column_slice(&phi));
            for c in 0..nc {
                self.x[nd + c] -= dx[c];
            }
        }
        if self.constraint_residual()? <= 10.0 * tol {
            Ok(true)
        } else {
            Err(Failure::model(format!(
                "state constraints cannot be satisfied at t = {}",
                self.t
            )))
        }
    }

    /// `fmi2NewDiscreteStates`: one event pass (see the module docs of `export`).
    pub fn new_discrete_states(&mut self, info: &mut fmi2EventInfo) -> Outcome {
        let (nd, nz) = (self.layout.nd, self.layout.nz);
        let t = self.t;
        let mut need_more = false;
        let mut xc_changed = false;
        self.compute_indicators()?;
        let triggered: Vec<usize> = (0..nz)
            .filter(|&i| match &self.pending {
                Pending::Initial => self.z[i] < 0.0,
                Pending::Crossings => self.z_prev[i] > 0.0 && self.z[i] <= 0.0,
                Pending::Iterate => self.z[i] <= 0.0,
                Pending::AfterUpdate(before) => before[i] > 0.0 && self.z[i] <= 0.0,
            })
            .collect();
        if !triggered.is_empty() {
            self.passes += 1;
            if self.passes > MAX_EVENT_PASSES {
                return Err(Failure::model(format!(
                    "events keep firing at t = {t}: {} event passes, event indicators {triggered:?} stay triggered",
                    self.passes - 1
                )));
            }
            let before: Vec<f64> = self.x[nd..].to_vec();
            let outcome = self
                .sys()
                .handle_event(t, &mut self.x, &self.u, &triggered)
                .map_err(|e| Failure::model(format!("event handler: {e}")))?;
            if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
                return Err(Failure::model(format!(
                    "state {i} is {} after the event at t = {t}",
                    self.x[i]
                )));
            }
            xc_changed |= self.x[nd..] != before[..];
            self.log.debug("logEvents", || {
                format!("event at t = {t}: indicators {triggered:?} fired, outcome {outcome:?}")
            });
            if outcome.stop {
                self.stopped = true;
            } else if outcome.iterate {
                self.pending = Pending::Iterate;
                need_more = true;
            }
        }
        if !self.stopped && !need_more {
            // Time events: the sample hits due now.
            let tol = 1e-12 * t.abs().max(1.0);
            let hits: Vec<usize> = (0..self.next_k.len())
                .filter(|&j| self.layout.sample_times[j].hit(self.next_k[j]) <= t + tol)
                .collect();
            if !hits.is_empty() {
                self.compute_indicators()?;
                let z_before = self.z.clone();
                let mut xd = vec![0.0; nd];
                self.sys()
                    .update(t, &hits, &self.x, &self.u, &mut xd)
                    .map_err(|e| Failure::model(format!("discrete update: {e}")))?;
                if let Some(i) = xd.iter().position(|v| !v.is_finite()) {
                    return Err(Failure::model(format!(
                        "discrete state {i} is {} after the update at t = {t}",
                        xd[i]
                    )));
                }
                self.x[..nd].copy_from_slice(&xd);
                for &j in &hits {
                    let r = self.layout.sample_times[j];
                    while r.hit(self.next_k[j]) <= t + tol {
                        self.next_k[j] += 1;
                    }
                }
                self.log.debug("logEvents", || {
                    format!("sample hit at t = {t}: rates {hits:?}")
                });
                self.compute_indicators()?;
                if (0..nz).any(|i| z_before[i] > 0.0 && self.z[i] <= 0.0) {
                    self.pending = Pending::AfterUpdate(z_before);
                    need_more = true;
                }
            }
        }
        if !need_more && !self.stopped && self.project()? {
            // A projection changed the continuous states: the integrator must restart.
            xc_changed = true;
        }
        if !need_more {
            self.compute_indicators()?;
            self.z_prev.copy_from_slice(&self.z);
            self.pending = Pending::Crossings;
        }
        info.newDiscreteStatesNeeded = need_more as fmi2Boolean;
        info.terminateSimulation = self.stopped as fmi2Boolean;
        info.nominalsOfContinuousStatesChanged = fmi2False;
        info.valuesOfContinuousStatesChanged = xc_changed as fmi2Boolean;
        match self.next_event_time() {
            Some(te) => {
                info.nextEventTimeDefined = fmi2True;
                info.nextEventTime = te;
            }
            None => {
                info.nextEventTimeDefined = fmi2False;
                info.nextEventTime = 0.0;
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    // ---------------------------------------------------------------------------------------
    // Co-Simulation

    /// Replaces the simulator by a fresh one at `(t, x)` with input `u_applied` and suggested
    /// step `h`, initialised at `t` without repeating the events and sample hits of `t`: the
    /// state a restored instance starts from, so that a run continued after `fmi2GetFMUstate`
    /// and one continued after `fmi2SetFMUstate` are bit-for-bit the same.
    fn rebase(&mut self, t: f64, x: &[f64], u_applied: &[f64], h: f64) -> Outcome<()> {
        self.sim = None;
        let err = |e: drake_core::Error| Failure::model(format!("restoring the simulator: {e}"));
        let mut sim = Simulator::new(self.sys(), t, Some(x), self.sim_options()).map_err(err)?;
        sim.set_input(u_applied).map_err(err)?;
        // Marks the simulator initialised (its events at t are undone by set_state).
        sim.advance_to(t).map_err(err)?;
        sim.set_state(t, x).map_err(err)?;
        sim.set_step_size(h);
        self.sim = Some(sim);
        Ok(())
    }

    /// `fmi2DoStep`: advances the core simulator from `tc` to `tc + h`, locating events inside.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Outcome {
        if !(h > 0.0 && h.is_finite()) {
            return Err(Failure::usage(format!(
                "fmi2DoStep: communicationStepSize {h} must be finite and > 0"
            )));
        }
        let tol = 1e-9 * self.t.abs().max(1.0);
        if !tc.is_finite() || (tc - self.t).abs() > tol {
            return Err(Failure::usage(format!(
                "fmi2DoStep: currentCommunicationPoint {tc} is not the instance's time {}",
                self.t
            )));
        }
        if self.stopped {
            self.phase = Phase::StepFailed;
            return Ok(fmi2Status::fmi2Discard);
        }
        // A communication point a few ulps away from a sample hit is the hit: the simulator
        // would otherwise take a step of a few ulps after it, which its step-size controller
        // then keeps as the next step (and underflows).
        let mut target = tc + h;
        for r in &self.layout.sample_times {
            let k = ((target - r.offset) / r.period).round() as i64;
            let hit = r.hit(k);
            if hit > self.t && (hit - target).abs() <= 8.0 * f64::EPSILON * target.abs().max(1.0) {
                target = hit;
            }
        }
        let sim = self
            .sim
            .as_mut()
            .expect("a simulator exists after initialization");
        // The last good state, kept in preallocated buffers (no allocation per step).
        let (t0, h0) = (sim.time(), sim.step_size());
        self.good_x.copy_from_slice(sim.state());
        self.good_u.copy_from_slice(sim.input());
        let result = sim.set_input(&self.u).and_then(|()| sim.advance_to(target));
        match result {
            Ok(Advance::Reached) => {
                self.t = target;
                self.x.copy_from_slice(sim.state());
                Ok(fmi2Status::fmi2OK)
            }
            Ok(Advance::Stopped(ts)) => {
                self.t = ts;
                self.x.copy_from_slice(sim.state());
                self.stopped = true;
                self.phase = Phase::StepFailed;
                self.log.debug("logEvents", || {
                    format!("the model stopped the simulation at t = {ts}")
                });
                Ok(fmi2Status::fmi2Discard)
            }
            Err(e) => {
                let message = format!("fmi2DoStep from t = {tc} to {target}: {e}");
                // Keep the last good state.
                self.t = t0;
                self.x.copy_from_slice(&self.good_x);
                let (x0, u0) = (self.good_x.clone(), self.good_u.clone());
                self.rebase(t0, &x0, &u0, h0)?;
                Err(Failure::model(message))
            }
        }
    }

    /// The time reached (fmi2LastSuccessfulTime).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Whether the model stopped the simulation (fmi2Terminated).
    pub fn stopped(&self) -> bool {
        self.stopped
    }

    // ---------------------------------------------------------------------------------------
    // Directional derivatives

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J dv_known` with J the partial
    /// derivatives of the unknowns (derivatives, outputs) with respect to the knowns (states,
    /// inputs). Exact when the system provides jacobians, else Richardson-extrapolated central
    /// differences.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Outcome {
        let call = "fmi2GetDirectionalDerivative";
        let (n, nd, nc, nu, ny) = (
            self.layout.n(),
            self.layout.nd,
            self.layout.nc,
            self.layout.nu,
            self.layout.ny,
        );
        let mut dx = vec![0.0; n];
        let mut du = vec![0.0; nu];
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = self.real_var(vr, call)?;
            if !dv.is_finite() {
                return Err(Failure::usage(format!(
                    "{call}: seed {dv} for '{}' is not finite",
                    v.name
                )));
            }
            match v.role {
                Role::ContinuousState(i) | Role::DiscreteState(i) => dx[i] += dv,
                Role::Input(i) => du[i] += dv,
                _ => {
                    return Err(Failure::usage(format!(
                        "{call}: '{}' is not a known (a state or an input)",
                        v.name
                    )))
                }
            }
        }
        let targets = unknowns
            .iter()
            .map(|&vr| {
                let v = self.real_var(vr, call)?;
                match v.role {
                    Role::Derivative(i) => Ok(i),
                    Role::Output(i) => Ok(nc + i),
                    _ => Err(Failure::usage(format!(
                        "{call}: '{}' is not an unknown (a derivative or an output)",
                        v.name
                    ))),
                }
            })
            .collect::<Outcome<Vec<usize>>>()?;
        let sys = self.sys();
        let (t, x, u) = (self.t, self.x.clone(), self.u.clone());
        let merr = |e: drake_core::Error| Failure::model(format!("{call}: {e}"));
        // Exact jacobians where the system has them.
        let mut jv = vec![0.0; nc + ny];
        let mut exact_f = nc == 0;
        let mut exact_g = ny == 0;
        if nc > 0 {
            let (mut a, mut b) = (vec![0.0; nc * n], vec![0.0; nc * nu]);
            if sys
                .dynamics_jacobian(t, &x, &u, &mut a, &mut b)
                .map_err(merr)?
            {
                for r in 0..nc {
                    jv[r] = (0..n).map(|c| a[c * nc + r] * dx[c]).sum::<f64>()
                        + (0..nu).map(|c| b[c * nc + r] * du[c]).sum::<f64>();
                }
                exact_f = true;
            }
        }
        if ny > 0 {
            let (mut c, mut d) = (vec![0.0; ny * n], vec![0.0; ny * nu]);
            if sys
                .output_jacobian(t, &x, &u, &mut c, &mut d)
                .map_err(merr)?
            {
                for r in 0..ny {
                    jv[nc + r] = (0..n).map(|k| c[k * ny + r] * dx[k]).sum::<f64>()
                        + (0..nu).map(|k| d[k * ny + r] * du[k]).sum::<f64>();
                }
                exact_g = true;
            }
        }
        if !(exact_f && exact_g) {
            // Central differences along the seed direction, with one Richardson step:
            // error O(h^4) instead of O(h^2).
            let scale = x.iter().chain(&u).fold(1.0f64, |m, v| m.max(v.abs()));
            let dir = dx.iter().chain(&du).fold(0.0f64, |m, v| m.max(v.abs()));
            if dir > 0.0 {
                let h = f64::EPSILON.powf(0.2) * scale / dir;
                let mut xs = x.clone();
                let mut us = u.clone();
                let mut out = vec![0.0; nc + ny];
                let mut eval = |s: f64, out: &mut [f64]| -> Outcome<()> {
                    for i in 0..n {
                        xs[i] = x[i] + s * dx[i];
                    }
                    for i in 0..nu {
                        us[i] = u[i] + s * du[i];
                    }
                    let (f, g) = out.split_at_mut(nc);
                    if nc > 0 {
                        sys.dynamics(t, &xs, &us, f).map_err(merr)?;
                    }
                    if ny > 0 {
                        sys.output(t, &xs, &us, g).map_err(merr)?;
                    }
                    Ok(())
                };
                let mut central = |h: f64| -> Outcome<Vec<f64>> {
                    let mut plus = vec![0.0; nc + ny];
                    eval(h, &mut plus)?;
                    eval(-h, &mut out)?;
                    Ok(plus
                        .iter()
                        .zip(&out)
                        .map(|(p, m)| (p - m) / (2.0 * h))
                        .collect())
                };
                let d1 = central(h)?;
                let d2 = central(0.5 * h)?;
                for r in 0..nc + ny {
                    let fd = (4.0 * d2[r] - d1[r]) / 3.0;
                    if (r < nc && !exact_f) || (r >= nc && !exact_g) {
                        jv[r] = fd;
                    }
                }
            } else {
                for (r, v) in jv.iter_mut().enumerate() {
                    if (r < nc && !exact_f) || (r >= nc && !exact_g) {
                        *v = 0.0;
                    }
                }
            }
        }
        let _ = nd;
        for (out, &r) in dv_unknown.iter_mut().zip(&targets) {
            *out = jv[r];
        }
        Ok(fmi2Status::fmi2OK)
    }

    // ---------------------------------------------------------------------------------------
    // Saved states

    /// The instance's complete state in the versioned byte format of [`state`](super::state).
    pub fn save(&mut self) -> Outcome<Vec<u8>> {
        let l = &self.layout;
        let mut w = Writer::new(&l.guid, self.interface == Interface::CoSimulation);
        w.u32(self.phase.bit() as u32);
        w.counts(&[l.n(), l.nu, l.nz, l.parameters.len(), l.sample_times.len()]);
        w.f64(self.t);
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(f64::NAN));
        w.f64(self.tolerance.unwrap_or(f64::NAN));
        w.u32(self.stopped as u32);
        w.f64s(&self.x);
        w.f64s(&self.u);
        w.f64s(&self.params);
        // Model Exchange event memory.
        let (code, before) = match &self.pending {
            Pending::Initial => (0, None),
            Pending::Crossings => (1, None),
            Pending::Iterate => (2, None),
            Pending::AfterUpdate(b) => (3, Some(b.clone())),
        };
        w.u32(code);
        w.f64s(&self.z_prev);
        w.f64s(&before.unwrap_or_else(|| vec![0.0; l.nz]));
        w.u32(self.passes as u32);
        for &k in &self.next_k {
            w.i64(k);
        }
        // Co-Simulation: the simulator's time, state, applied input and step size.
        match self.sim.as_ref() {
            Some(sim) => {
                w.u32(1);
                let (t, x, u, h) = (
                    sim.time(),
                    sim.state().to_vec(),
                    sim.input().to_vec(),
                    sim.step_size(),
                );
                w.f64(t);
                w.f64s(&x);
                w.f64s(&u);
                w.f64(h);
                // The live run continues from the same fresh simulator a restore makes.
                self.rebase(t, &x, &u, h)?;
            }
            None => w.u32(0),
        }
        Ok(w.finish())
    }

    /// Restores a state written by [`save`](Self::save) (checked before anything changes).
    pub fn restore(&mut self, bytes: &[u8]) -> Outcome {
        let l = &self.layout;
        let mut r = Reader::new(bytes, &l.guid, self.interface == Interface::CoSimulation)
            .map_err(Failure::usage)?;
        let bad = |e: String| Failure::usage(format!("fmi2SetFMUstate: {e}"));
        let phase_bits = r.u32().map_err(bad)?;
        r.expect_counts(&[l.n(), l.nu, l.nz, l.parameters.len(), l.sample_times.len()])
            .map_err(bad)?;
        let t = r.f64().map_err(bad)?;
        let start_time = r.f64().map_err(bad)?;
        let stop = r.f64().map_err(bad)?;
        let tol = r.f64().map_err(bad)?;
        let stopped = r.u32().map_err(bad)? != 0;
        let x = r.f64s(l.n()).map_err(bad)?;
        let u = r.f64s(l.nu).map_err(bad)?;
        let params = r.f64s(l.parameters.len()).map_err(bad)?;
        let code = r.u32().map_err(bad)?;
        let z_prev = r.f64s(l.nz).map_err(bad)?;
        let before = r.f64s(l.nz).map_err(bad)?;
        let passes = r.u32().map_err(bad)? as usize;
        let mut next_k = Vec::with_capacity(l.sample_times.len());
        for _ in 0..l.sample_times.len() {
            next_k.push(r.i64().map_err(bad)?);
        }
        let sim_state = if r.u32().map_err(bad)? == 1 {
            let st = r.f64().map_err(bad)?;
            let sx = r.f64s(l.n()).map_err(bad)?;
            let su = r.f64s(l.nu).map_err(bad)?;
            let sh = r.f64().map_err(bad)?;
            Some((st, sx, su, sh))
        } else {
            None
        };
        r.end().map_err(bad)?;
        let phase = [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::EventMode,
            Phase::ContinuousTimeMode,
            Phase::StepComplete,
            Phase::StepFailed,
            Phase::StepCanceled,
            Phase::Terminated,
            Phase::Error,
        ]
        .into_iter()
        .find(|p| p.bit() as u32 == phase_bits)
        .ok_or_else(|| bad(format!("invalid saved phase {phase_bits}")))?;
        let pending = match code {
            0 => Pending::Initial,
            1 => Pending::Crossings,
            2 => Pending::Iterate,
            3 => Pending::AfterUpdate(before),
            c => return Err(bad(format!("invalid saved event state {c}"))),
        };
        // Apply.
        self.sim = None;
        for (i, &v) in params.iter().enumerate() {
            if self.params[i].to_bits() != v.to_bits() {
                self.sys()
                    .set_parameter_shared(i, v)
                    .map_err(|e| Failure::model(format!("restoring parameter {i}: {e}")))?;
                self.params[i] = v;
            }
        }
        self.phase = phase;
        self.t = t;
        self.start_time = start_time;
        self.stop_time = (!stop.is_nan()).then_some(stop);
        self.tolerance = (!tol.is_nan()).then_some(tol);
        self.stopped = stopped;
        self.x = x;
        self.u = u;
        self.z_prev = z_prev;
        self.pending = pending;
        self.passes = passes;
        self.next_k = next_k;
        if let Some((st, sx, su, sh)) = sim_state {
            self.rebase(st, &sx, &su, sh)?;
        }
        Ok(fmi2Status::fmi2OK)
    }
}
