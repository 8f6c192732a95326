//! What the master steps: Co-Simulation FMU instances, and any [`System`] (native, or an
//! imported Model Exchange FMU) run by the core simulator between communication points.

use std::sync::Arc;

use drake_core::{EventRows, SimulationOptions, Simulator, SimulatorState, System};
use drake_xml::fmi2::Causality;

use crate::import::{apply_start_values, depends, input_start, ports, PortGroup};
use crate::import::{
    Error, Fmu, FmuState, Instance, InstanceOptions, Interface, Port, Result, StartValue,
};

/// How a step ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step reached `t + h`.
    Done,
    /// The unit cannot complete this step (`fmi2Discard`): retry smaller after a rollback.
    Discard,
    /// The unit stopped the simulation at this time.
    Terminated(f64),
}

/// A co-simulation unit: inputs held over a step, outputs read at communication points.
pub trait Unit {
    /// The unit's (component's) name.
    fn name(&self) -> &str;
    /// Input names.
    fn input_names(&self) -> Vec<String>;
    /// Output names.
    fn output_names(&self) -> Vec<String>;
    /// Whether output `o` depends directly on input `i` (at the same instant).
    fn feedthrough(&self, o: usize, i: usize) -> bool;
    /// Enters initialization (FMUs: setup experiment, start values, initialization mode) at
    /// `t0`, with the stop time and the relative tolerance the run asks for (`None`: the
    /// unit's default; see [`MasterOptions::tolerance`](super::MasterOptions::tolerance)).
    fn enter_initialization(
        &mut self,
        t0: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<()>;
    /// Leaves initialization.
    fn exit_initialization(&mut self) -> Result<()>;
    /// The values the inputs hold while no connection or signal drives them (FMUs: their
    /// start values); zero by default.
    fn input_starts(&self, u: &mut [f64]) {
        u.fill(0.0);
    }
    /// Sets the inputs (held until the next call).
    fn set_inputs(&mut self, u: &[f64]) -> Result<()>;
    /// Reads the outputs at the current time.
    fn get_outputs(&mut self, y: &mut [f64]) -> Result<()>;
    /// Steps from `t` to `t + h` with the inputs held.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome>;
    /// Whether [`save`](Unit::save) and [`restore`](Unit::restore) work.
    fn can_rollback(&self) -> bool;
    /// Why rollback is impossible (for error messages).
    fn rollback_problem(&self) -> String {
        format!("'{}' cannot save and restore its state", self.name())
    }
    /// Saves the state in slot `slot` (0 or 1).
    fn save(&mut self, slot: usize) -> Result<()>;
    /// Restores the state saved in slot `slot`.
    fn restore(&mut self, slot: usize) -> Result<()>;
    /// Whether the unit accepts a step size other than the nominal one.
    fn variable_step(&self) -> bool {
        true
    }
    /// Ends the simulation (FMUs: `fmi2Terminate`).
    fn terminate(&mut self) -> Result<()> {
        Ok(())
    }
    /// Asks the unit to keep its outputs just before and after each event inside its steps,
    /// when it knows them (a [`SystemUnit`]; a Co-Simulation FMU does not tell).
    fn record_events(&mut self, _on: bool) {}
    /// The event rows kept since the last [`clear_event_rows`](Unit::clear_event_rows) (a
    /// [`restore`](Unit::restore) drops those of the steps it undoes).
    fn event_rows(&self) -> Option<&EventRows> {
        None
    }
    /// Forgets the event rows kept.
    fn clear_event_rows(&mut self) {}
    /// The unit as a `Send` object when it may step on another thread while other units
    /// step ([`MasterOptions::threads`](super::MasterOptions::threads)); `None`, the
    /// default, keeps it on the calling thread.
    fn as_send(&mut self) -> Option<&mut (dyn Unit + Send + 'static)> {
        None
    }
    /// Puts the unit back where it was when it was made, with `start_values` replacing the
    /// start values it was made with (set in the next
    /// [`enter_initialization`](Unit::enter_initialization), as for a new unit), so that the
    /// next run gives the same results, bit for bit, as one of a new unit made with them
    /// (FMUs: `fmi2Reset` / `fmi3Reset`). `Ok(false)`, the default: the unit cannot; an
    /// error: the unit failed to reset and must not run again. Either way, make a new one.
    fn reset(&mut self, _start_values: &[(String, StartValue)]) -> Result<bool> {
        Ok(false)
    }
}

/// A Co-Simulation FMU instance as a unit.
pub struct FmuUnit {
    inst: Instance,
    inputs: Vec<Port>,
    outputs: Vec<Port>,
    input_start: Vec<f64>,
    in_group: PortGroup,
    out_group: PortGroup,
    start_values: Vec<(String, StartValue)>,
    tolerance: Option<f64>,
    states: [Option<FmuState>; 2],
    rollback: bool,
    variable_step: bool,
    thread_safe: bool,
}

impl FmuUnit {
    /// Instantiates `fmu` for Co-Simulation as `name`; `start_values` are set before
    /// initialization; `extra_outputs` (any variables) are read as outputs too.
    pub fn new(
        fmu: &Arc<Fmu>,
        name: &str,
        start_values: Vec<(String, StartValue)>,
        extra_outputs: &[String],
        options: &InstanceOptions,
    ) -> Result<FmuUnit> {
        let md = fmu.model_description();
        let cs = md
            .co_simulation
            .as_ref()
            .ok_or_else(|| Error::Unsupported {
                path: fmu.path().into(),
                message: format!("component '{name}': the FMU does not support Co-Simulation"),
            })?;
        let (rollback, variable_step) = (
            cs.can_get_and_set_fmu_state,
            cs.can_handle_variable_communication_step_size,
        );
        let (inputs, outputs) = ports(fmu, extra_outputs)?;
        let input_start = input_starts(fmu, &inputs, &start_values);
        let inst = fmu.instantiate(name, Interface::CoSimulation, options)?;
        if options.logging {
            let _ = inst.set_debug_logging(true);
        }
        Ok(FmuUnit {
            in_group: PortGroup::new(&inputs),
            out_group: PortGroup::new(&outputs),
            inputs,
            outputs,
            input_start,
            tolerance: md.default_experiment.as_ref().and_then(|d| d.tolerance),
            inst,
            start_values,
            states: [None, None],
            rollback,
            variable_step,
            thread_safe: fmu.thread_safe(Interface::CoSimulation),
        })
    }

    /// Keeps the unit on the master's calling thread in parallel runs (for an FMU whose
    /// instances share state without saying `canBeInstantiatedOnlyOncePerProcess`).
    pub fn single_threaded(mut self) -> Self {
        self.thread_safe = false;
        self
    }

    /// Whether the unit may step on another thread (see [`single_threaded`](Self::single_threaded)).
    pub fn thread_safe(&self) -> bool {
        self.thread_safe
    }

    /// The instance.
    pub fn instance(&self) -> &Instance {
        &self.inst
    }

    /// The input ports.
    pub fn inputs(&self) -> &[Port] {
        &self.inputs
    }

    /// The output ports.
    pub fn outputs(&self) -> &[Port] {
        &self.outputs
    }
}

impl Unit for FmuUnit {
    fn name(&self) -> &str {
        self.inst.name()
    }
    fn input_names(&self) -> Vec<String> {
        self.inputs.iter().map(|p| p.name.clone()).collect()
    }
    fn output_names(&self) -> Vec<String> {
        self.outputs.iter().map(|p| p.name.clone()).collect()
    }
    fn feedthrough(&self, o: usize, i: usize) -> bool {
        let ov = &self.outputs[o];
        let md = self.inst.fmu().model_description();
        if md.model_variables[ov.index].causality != Causality::Output {
            return false;
        }
        depends(self.inst.fmu(), ov.index, self.inputs[i].index)
    }
    fn enter_initialization(
        &mut self,
        t0: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<()> {
        self.inst
            .setup_experiment(tolerance.or(self.tolerance), t0, stop)?;
        apply_start_values(&self.inst, self.inst.fmu(), &self.start_values)?;
        self.inst.enter_initialization_mode()
    }
    fn exit_initialization(&mut self) -> Result<()> {
        self.inst.exit_initialization_mode()
    }
    fn input_starts(&self, u: &mut [f64]) {
        u.copy_from_slice(&self.input_start);
    }
    #[inline]
    fn set_inputs(&mut self, u: &[f64]) -> Result<()> {
        self.in_group.set(&self.inst, u)
    }
    #[inline]
    fn get_outputs(&mut self, y: &mut [f64]) -> Result<()> {
        self.out_group.get(&self.inst, y)
    }
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        match self.inst.do_step(t, h, !self.rollback) {
            Ok(()) => Ok(StepOutcome::Done),
            Err(e) if e.is_discard() => {
                if self.inst.terminated_status().unwrap_or(false) {
                    let ts = self.inst.last_successful_time().unwrap_or(t);
                    Ok(StepOutcome::Terminated(ts))
                } else {
                    Ok(StepOutcome::Discard)
                }
            }
            Err(e) => Err(e),
        }
    }
    fn can_rollback(&self) -> bool {
        self.rollback && self.inst.has_state_functions()
    }
    fn rollback_problem(&self) -> String {
        format!(
            "component '{}' ({}) cannot roll back: its model description says canGetAndSetFMUstate=\"false\"",
            self.inst.name(),
            self.inst.fmu().path().display()
        )
    }
    fn save(&mut self, slot: usize) -> Result<()> {
        match &mut self.states[slot] {
            Some(s) => self.inst.update_state(s),
            None => {
                self.states[slot] = Some(self.inst.get_state()?);
                Ok(())
            }
        }
    }
    fn restore(&mut self, slot: usize) -> Result<()> {
        match &self.states[slot] {
            Some(s) => self.inst.set_state(s),
            None => Err(Error::Unsupported {
                path: self.inst.fmu().path().into(),
                message: format!(
                    "component '{}': no saved state to restore",
                    self.inst.name()
                ),
            }),
        }
    }
    fn variable_step(&self) -> bool {
        self.variable_step
    }
    fn terminate(&mut self) -> Result<()> {
        for s in self.states.iter_mut() {
            if let Some(s) = s.take() {
                let _ = self.inst.free_state(s);
            }
        }
        self.inst.terminate()
    }
    fn as_send(&mut self) -> Option<&mut (dyn Unit + Send + 'static)> {
        if self.thread_safe {
            Some(self)
        } else {
            None
        }
    }
    /// `fmi2Reset` / `fmi3Reset` (any FMU states saved are freed first), then the new start
    /// values, applied by [`enter_initialization`](Unit::enter_initialization) as for a new
    /// unit: the one path from settings to an initialized FMU.
    fn reset(&mut self, start_values: &[(String, StartValue)]) -> Result<bool> {
        for s in self.states.iter_mut() {
            if let Some(s) = s.take() {
                self.inst.free_state(s)?;
            }
        }
        self.inst.reset()?;
        self.input_start = input_starts(self.inst.fmu(), &self.inputs, start_values);
        self.start_values = start_values.to_vec();
        Ok(true)
    }
}

/// The values the inputs `inputs` of `fmu` hold while nothing drives them, with
/// `start_values` given.
fn input_starts(fmu: &Fmu, inputs: &[Port], start_values: &[(String, StartValue)]) -> Vec<f64> {
    inputs
        .iter()
        .map(|p| input_start(fmu, p, start_values))
        .collect()
}

/// Any [`System`] as a unit: one core [`Simulator`] owns the system for the unit's life and
/// advances it over each communication step with the inputs held, so the integrator's
/// step-size memory and the sample schedule carry over from step to step (a sample hit on a
/// communication point is taken once, at the end of the step that reaches it). Rollback saves
/// and restores the simulator's whole stepping state ([`Simulator::snapshot_into`], two slots
/// allocated once), which is complete for native systems (their state is all in `x`); pass
/// `rollback = false` for systems with hidden state (an imported Model Exchange FMU).
pub struct SystemUnit {
    name: String,
    sim: Simulator<Box<dyn System>>,
    input_start: Vec<f64>,
    saved: [SimulatorState; 2],
    rollback: bool,
}

impl SystemUnit {
    /// Wraps `sys` under `name` with simulator options `opts` (recording is turned off).
    pub fn new(
        name: &str,
        sys: Box<dyn System>,
        opts: SimulationOptions,
        rollback: bool,
    ) -> Result<Self> {
        let opts = SimulationOptions {
            recording: drake_core::Recording::Off,
            ..opts
        };
        let sim = Simulator::new(sys, 0.0, None, opts)?;
        let saved = [sim.snapshot(), sim.snapshot()];
        Ok(SystemUnit {
            name: name.to_string(),
            input_start: vec![0.0; sim.input().len()],
            sim,
            saved,
            rollback,
        })
    }

    /// The values the inputs hold while nothing drives them (default zero), e.g. an imported
    /// FMU's [`FmuSystem::input_starts`](crate::import::FmuSystem::input_starts).
    pub fn with_input_starts(mut self, u0: &[f64]) -> Result<Self> {
        self.sim.set_input(u0)?;
        self.input_start.copy_from_slice(u0);
        Ok(self)
    }

    /// The simulator (time, state, options, the system).
    pub fn simulator(&self) -> &Simulator<Box<dyn System>> {
        &self.sim
    }
}

impl Unit for SystemUnit {
    fn name(&self) -> &str {
        &self.name
    }
    fn input_names(&self) -> Vec<String> {
        self.sim.system().input_frame().coordinates().to_vec()
    }
    fn output_names(&self) -> Vec<String> {
        self.sim.system().output_frame().coordinates().to_vec()
    }
    fn feedthrough(&self, o: usize, i: usize) -> bool {
        self.sim.system().feedthrough(o, i)
    }
    fn enter_initialization(
        &mut self,
        t0: f64,
        _stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<()> {
        if let Some(tol) = tolerance {
            let opts = SimulationOptions {
                rtol: tol,
                atol: tol,
                ..self.sim.options().clone()
            };
            self.sim.set_options(opts)?;
        }
        Ok(self.sim.reset(t0, None)?)
    }
    fn exit_initialization(&mut self) -> Result<()> {
        // The initial state for the inputs set during initialization.
        Ok(self.sim.reset(self.sim.time(), None)?)
    }
    fn input_starts(&self, u: &mut [f64]) {
        u.copy_from_slice(&self.input_start);
    }
    #[inline]
    fn set_inputs(&mut self, u: &[f64]) -> Result<()> {
        Ok(self.sim.set_input(u)?)
    }
    #[inline]
    fn get_outputs(&mut self, y: &mut [f64]) -> Result<()> {
        Ok(self.sim.output(y)?)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        if self.sim.is_stopped() {
            return Ok(StepOutcome::Terminated(self.sim.time()));
        }
        let now = self.sim.time();
        // The master's communication points and the simulator's time agree up to the hit
        // tolerance (a target near a sample hit is moved onto it).
        if (t - now).abs() > 1e-9 * (1.0 + t.abs()) {
            return Err(Error::Simulation(drake_core::Error::invalid(
                &self.name,
                format!("asked to step from t = {t}, but the unit is at t = {now}"),
            )));
        }
        match self.sim.advance_to((t + h).max(now))? {
            drake_core::Advance::Reached => Ok(StepOutcome::Done),
            drake_core::Advance::Stopped(ts) => Ok(StepOutcome::Terminated(ts)),
        }
    }
    fn can_rollback(&self) -> bool {
        self.rollback
    }
    fn rollback_problem(&self) -> String {
        format!(
            "component '{}' cannot roll back (a system with state outside x, e.g. an imported Model Exchange FMU)",
            self.name
        )
    }
    fn save(&mut self, slot: usize) -> Result<()> {
        self.sim.snapshot_into(&mut self.saved[slot]);
        Ok(())
    }
    fn restore(&mut self, slot: usize) -> Result<()> {
        self.sim.clear_event_rows();
        Ok(self.sim.restore(&self.saved[slot])?)
    }
    fn record_events(&mut self, on: bool) {
        self.sim.record_event_outputs(on);
    }
    fn event_rows(&self) -> Option<&EventRows> {
        self.sim.event_rows()
    }
    fn clear_event_rows(&mut self) {
        self.sim.clear_event_rows();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::master::{CoSimulation, MasterOptions};
    use drake_core::{simulate, Frame, SampleTime};

    /// A counter: `x[k+1] = x[k] + 1` every 0.1 s, output `x`.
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
        fn output_frame(&self) -> Frame {
            Frame::new("counter_y", ["n"])
        }
        fn dynamics(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> drake_core::Result<()> {
            Ok(())
        }
        fn update(
            &self,
            _: f64,
            _: &[usize],
            x: &[f64],
            _: &[f64],
            xd: &mut [f64],
        ) -> drake_core::Result<()> {
            xd[0] = x[0] + 1.0;
            Ok(())
        }
        fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> drake_core::Result<()> {
            y[0] = x[0];
            Ok(())
        }
    }

    #[test]
    fn a_sample_hit_on_every_communication_point_is_taken_once() {
        let mut m = CoSimulation::new("counter");
        let unit = SystemUnit::new("counter", Box::new(Counter), Default::default(), true).unwrap();
        m.add(Box::new(unit)).unwrap();
        let mut rows = Vec::new();
        let opts = MasterOptions {
            stop_time: 1.0,
            step_size: 0.1,
            ..Default::default()
        };
        m.run(&opts, &mut |t, y| {
            rows.push((t, y[0]));
            Ok(())
        })
        .unwrap();
        assert_eq!(rows.len(), 11);
        // At t = 0 the outputs are read before the first hit; after each communication step the
        // hit at its end has been taken, as in the core simulator run to the same time.
        assert_eq!(rows[0], (0.0, 0.0));
        for &(t, n) in &rows[1..] {
            let sim = simulate(&Counter, (0.0, t), None, &Default::default()).unwrap();
            assert_eq!(n, sim.final_state[0], "t = {t}");
        }
        assert_eq!(rows[10].1, 11.0);
    }
}
