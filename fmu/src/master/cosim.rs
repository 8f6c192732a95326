//! The co-simulation algorithm (see the [module docs](super)).

use std::path::PathBuf;

use super::pool::Pool;
use super::unit::{StepOutcome, Unit};
use crate::import::{Error, Result, StartValue};

/// The order in which units are stepped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Order {
    /// Topological order of the coupling graph, each unit reading the newest outputs.
    #[default]
    GaussSeidel,
    /// Every unit reads the outputs at the start of the step.
    Jacobi,
}

impl Order {
    /// The order named `gauss-seidel` or `jacobi` (as on the command line).
    pub fn from_name(name: &str) -> Option<Order> {
        match name {
            "gauss-seidel" => Some(Order::GaussSeidel),
            "jacobi" => Some(Order::Jacobi),
            _ => None,
        }
    }
}

/// How algebraic loops and strongly coupled components are solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LoopSolver {
    /// No iteration: feedback loops are explicit (one unit reads the previous step's value);
    /// algebraic loops are an error.
    #[default]
    None,
    /// Fixed-point iteration.
    FixedPoint,
    /// Newton's method with a finite-difference Jacobian.
    Newton,
}

impl LoopSolver {
    /// The solver named `none`, `fixed-point` or `newton` (as on the command line).
    pub fn from_name(name: &str) -> Option<LoopSolver> {
        match name {
            "none" => Some(LoopSolver::None),
            "fixed-point" => Some(LoopSolver::FixedPoint),
            "newton" => Some(LoopSolver::Newton),
            _ => None,
        }
    }
}

/// Step-size control by step doubling (see the [module docs](super)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepControl {
    /// Tolerance of the error estimate (relative to `1 + |y|`).
    pub tolerance: f64,
    /// Smallest step before the run fails.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
}

impl StepControl {
    /// Control to `tolerance` with steps of at most `step` (the nominal communication step)
    /// and at least `1e-6 step`.
    pub fn up_to(tolerance: f64, step: f64) -> StepControl {
        StepControl {
            tolerance,
            min_step: step * 1e-6,
            max_step: step,
        }
    }
}

/// Options of [`CoSimulation::run`].
#[derive(Clone, Debug, PartialEq)]
pub struct MasterOptions {
    /// Start time.
    pub start_time: f64,
    /// Stop time.
    pub stop_time: f64,
    /// Communication step (the first step with step control).
    pub step_size: f64,
    /// Results are reported every `output_interval` (default: every communication step).
    pub output_interval: Option<f64>,
    /// Stepping order.
    pub order: Order,
    /// Solver of loops.
    pub loop_solver: LoopSolver,
    /// Tolerance of loop iterations (relative to `1 + |w|`).
    pub loop_tolerance: f64,
    /// Iterations allowed per loop solve.
    pub max_loop_iterations: usize,
    /// Step-size control (needs rollback).
    pub step_control: Option<StepControl>,
    /// The units' relative tolerance, given to each at initialization: FMUs through
    /// `fmi2SetupExperiment` (toleranceDefined = true), [`SystemUnit`](super::SystemUnit)s
    /// to their integrator (`rtol = atol`). `None`: each FMU's default experiment's (or none),
    /// each system unit's own options.
    pub tolerance: Option<f64>,
    /// Retry a discarded step with half the step size (needs rollback).
    pub retry_on_discard: bool,
    /// Retries of one step.
    pub max_retries: usize,
    /// After each step, set the inputs of direct-feedthrough units at `t + h` and read their
    /// outputs again, so outputs at a communication point are consistent with the inputs
    /// there. `false` gives plain Jacobi/Gauss-Seidel as fmpy's `simulate_ssp` and ecos do.
    pub consistent_outputs: bool,
    /// Record the outputs just before and just after each event inside a step, at the event
    /// time, as fmpy does for Model Exchange (from units that know them, see
    /// [`Unit::event_rows`]; the other units' outputs in such a row are the newest known,
    /// those held over the step). An event on a communication point adds only the row
    /// before it (the point's own row is the one after).
    pub record_events: bool,
    /// Connected inputs read 0 during the first step (what fmpy's `simulate_ssp` does: it
    /// initialises every connector to 0), for comparisons.
    pub zero_initial_inputs: bool,
    /// Threads stepping the units (1: all on the calling thread). With more, the units of
    /// a Jacobi step are stepped on a pool of that many threads (the caller included); the
    /// results are bit-identical to a serial run (each unit's step reads only inputs set
    /// before the step). Units that are not thread-safe ([`Unit::as_send`] gives `None`: an
    /// FMU with `canBeInstantiatedOnlyOncePerProcess`, one flagged by
    /// [`FmuUnit::single_threaded`](super::FmuUnit::single_threaded), any system unit) stay
    /// on the calling thread. Gauss-Seidel steps stay serial.
    pub threads: usize,
}

impl Default for MasterOptions {
    fn default() -> Self {
        MasterOptions {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 1e-3,
            output_interval: None,
            order: Order::GaussSeidel,
            loop_solver: LoopSolver::None,
            loop_tolerance: 1e-10,
            max_loop_iterations: 100,
            step_control: None,
            tolerance: None,
            retry_on_discard: true,
            max_retries: 10,
            consistent_outputs: true,
            record_events: false,
            zero_initial_inputs: false,
            threads: 1,
        }
    }
}

/// A connection from an output to an input, `u = factor * y + offset`. Several connections
/// into one input are summed.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// Source unit and output index.
    pub from: (usize, usize),
    /// Destination unit and input index.
    pub to: (usize, usize),
    /// Factor of the linear transformation.
    pub factor: f64,
    /// Offset of the linear transformation.
    pub offset: f64,
}

/// An external input signal `u(t)` (sampled at communication points).
pub type Signal = Box<dyn Fn(f64) -> f64>;

/// What a run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSummary {
    /// The time reached.
    pub final_time: f64,
    /// Whether a unit stopped the run early.
    pub stopped: bool,
    /// Accepted communication steps.
    pub steps: u64,
    /// Steps redone (discard, step control).
    pub rejected_steps: u64,
    /// Loop iterations.
    pub loop_iterations: u64,
    /// Threads the run steps its units on (1 unless [`MasterOptions::threads`] asks for
    /// more and enough units may step on other threads).
    pub threads: usize,
}

/// A co-simulation: units and connections. See the [module docs](super).
pub struct CoSimulation {
    name: PathBuf,
    units: Vec<Box<dyn Unit>>,
    inputs: Vec<Vec<String>>,
    outputs: Vec<Vec<String>>,
    connections: Vec<Connection>,
    externals: Vec<((usize, usize), Signal)>,
}

/// How a driven input gets its value.
#[derive(Clone, Copy, Debug)]
enum Drive {
    /// External signal `signal`.
    External { input: usize, signal: usize },
    /// The sum of the connection terms `terms[start..end]`.
    Sum {
        input: usize,
        start: usize,
        end: usize,
    },
}

/// Precomputed layout of a run: index tables, resolved once, that the step loop reads.
struct Plan {
    y_off: Vec<usize>,
    u_off: Vec<usize>,
    /// Per unit `k`: its driven inputs, `drives[drive_off[k]..drive_off[k + 1]]` (inputs
    /// nothing drives hold their start values and are not visited).
    drive_off: Vec<usize>,
    drives: Vec<Drive>,
    /// Connection terms (flat output index, factor, offset), grouped per input.
    terms: Vec<(usize, f64, f64)>,
    /// Components in topological order; `cyclic` says whether a component has a cycle.
    components: Vec<Vec<usize>>,
    cyclic: Vec<bool>,
    /// Units with direct feedthrough, in feedthrough order, per component.
    has_feed: Vec<bool>,
    /// Whether a component holds an algebraic loop.
    algebraic: Vec<bool>,
    /// Whether any unit has direct feedthrough.
    any_feed: bool,
}

impl CoSimulation {
    /// An empty co-simulation; `name` (the SSP or FMU file) names it in errors.
    pub fn new(name: impl Into<PathBuf>) -> Self {
        CoSimulation {
            name: name.into(),
            units: Vec::new(),
            inputs: Vec::new(),
            outputs: Vec::new(),
            connections: Vec::new(),
            externals: Vec::new(),
        }
    }

    /// Adds a unit; returns its index. Unit names must be unique.
    pub fn add(&mut self, unit: Box<dyn Unit>) -> Result<usize> {
        if self.units.iter().any(|u| u.name() == unit.name()) {
            return Err(Error::unsupported(
                &self.name,
                format!("two components are called '{}'", unit.name()),
            ));
        }
        self.inputs.push(unit.input_names());
        self.outputs.push(unit.output_names());
        self.units.push(unit);
        Ok(self.units.len() - 1)
    }

    /// The units.
    pub fn units(&self) -> &[Box<dyn Unit>] {
        &self.units
    }

    /// Resets unit `k` for another run with `start_values` ([`Unit::reset`]): `Ok(false)`
    /// when it cannot; after `Ok(false)` or an error, build the co-simulation anew.
    pub fn reset_unit(&mut self, k: usize, start_values: &[(String, StartValue)]) -> Result<bool> {
        self.units[k].reset(start_values)
    }

    /// The index of the unit called `name`.
    pub fn unit_index(&self, name: &str) -> Option<usize> {
        self.units.iter().position(|u| u.name() == name)
    }

    fn port(&self, unit: usize, name: &str, output: bool) -> Result<usize> {
        let list = if output {
            &self.outputs[unit]
        } else {
            &self.inputs[unit]
        };
        list.iter().position(|n| n == name).ok_or_else(|| {
            Error::variable(
                &self.name,
                format!(
                    "component '{}', {} '{name}'",
                    self.units[unit].name(),
                    if output { "output" } else { "input" }
                ),
                format!(
                    "no such {} (it has: {})",
                    if output { "output" } else { "input" },
                    list.join(", ")
                ),
            )
        })
    }

    /// Connects output `output` of unit `from` to input `input` of unit `to`.
    pub fn connect(&mut self, from: usize, output: &str, to: usize, input: &str) -> Result<()> {
        self.connect_linear(from, output, to, input, 1.0, 0.0)
    }

    /// Connects with the linear transformation `u = factor * y + offset`.
    pub fn connect_linear(
        &mut self,
        from: usize,
        output: &str,
        to: usize,
        input: &str,
        factor: f64,
        offset: f64,
    ) -> Result<()> {
        let o = self.port(from, output, true)?;
        let i = self.port(to, input, false)?;
        self.connections.push(Connection {
            from: (from, o),
            to: (to, i),
            factor,
            offset,
        });
        Ok(())
    }

    /// Drives input `input` of unit `to` by `signal(t)`.
    pub fn drive(&mut self, to: usize, input: &str, signal: Signal) -> Result<()> {
        let i = self.port(to, input, false)?;
        self.externals.push(((to, i), signal));
        Ok(())
    }

    /// The names of the recorded signals: every output as `component.output`.
    pub fn signal_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for (u, outs) in self.units.iter().zip(&self.outputs) {
            for o in outs {
                v.push(format!("{}.{o}", u.name()));
            }
        }
        v
    }

    fn plan(&self, opts: &MasterOptions) -> Result<Plan> {
        let n = self.units.len();
        let mut y_off = Vec::with_capacity(n + 1);
        let mut u_off = Vec::with_capacity(n + 1);
        let (mut yo, mut uo) = (0, 0);
        for k in 0..n {
            y_off.push(yo);
            u_off.push(uo);
            yo += self.outputs[k].len();
            uo += self.inputs[k].len();
        }
        y_off.push(yo);
        u_off.push(uo);
        let mut sources = vec![Vec::new(); uo];
        for c in &self.connections {
            sources[u_off[c.to.0] + c.to.1].push((y_off[c.from.0] + c.from.1, c.factor, c.offset));
        }
        let mut external = vec![None; uo];
        for (k, ((to, i), _)) in self.externals.iter().enumerate() {
            external[u_off[*to] + i] = Some(k);
        }
        // The index tables: per unit, its driven inputs in input order.
        let mut drive_off = Vec::with_capacity(n + 1);
        let mut drives = Vec::new();
        let mut terms = Vec::new();
        for k in 0..n {
            drive_off.push(drives.len());
            for input in u_off[k]..u_off[k + 1] {
                if let Some(signal) = external[input] {
                    drives.push(Drive::External { input, signal });
                } else if !sources[input].is_empty() {
                    let start = terms.len();
                    terms.extend_from_slice(&sources[input]);
                    drives.push(Drive::Sum {
                        input,
                        start,
                        end: terms.len(),
                    });
                }
            }
        }
        drive_off.push(drives.len());
        // Coupling graph and its strongly connected components (Tarjan), in topological order.
        let mut succ = vec![Vec::new(); n];
        for c in &self.connections {
            if !succ[c.from.0].contains(&c.to.0) {
                succ[c.from.0].push(c.to.0);
            }
        }
        let comps = tarjan(&succ);
        let cyclic: Vec<bool> = comps
            .iter()
            .map(|c| c.len() > 1 || succ[c[0]].contains(&c[0]))
            .collect();
        // Feedthrough: whether any output of a unit depends on an input at the same instant.
        let has_feed: Vec<bool> = (0..n)
            .map(|k| {
                (0..self.outputs[k].len())
                    .any(|o| (0..self.inputs[k].len()).any(|i| self.units[k].feedthrough(o, i)))
            })
            .collect();
        // Algebraic loops: cycles in the signal graph (output -> input by connection, input ->
        // output by feedthrough), restricted to each component.
        let mut algebraic = vec![false; comps.len()];
        for (ci, comp) in comps.iter().enumerate() {
            if !cyclic[ci] {
                continue;
            }
            // Unit-level graph of feedthrough edges: a -> b when an output of a that feeds b
            // reaches, through b's feedthrough, some output of b.
            let mut fsucc = vec![Vec::new(); n];
            for c in &self.connections {
                let (a, b) = (c.from.0, c.to.0);
                if comp.contains(&a) && comp.contains(&b) {
                    let i = c.to.1;
                    if (0..self.outputs[b].len()).any(|o| self.units[b].feedthrough(o, i)) {
                        fsucc[a].push(b);
                    }
                }
            }
            let sub = tarjan(&fsucc);
            if let Some(cycle) = sub
                .iter()
                .find(|s| comp.contains(&s[0]) && (s.len() > 1 || fsucc[s[0]].contains(&s[0])))
            {
                algebraic[ci] = true;
                if opts.loop_solver == LoopSolver::None {
                    let names: Vec<&str> = cycle.iter().map(|&k| self.units[k].name()).collect();
                    return Err(Error::unsupported(
                        &self.name,
                        format!(
                            "algebraic loop through the direct-feedthrough components {}: choose a loop solver (fixed-point or Newton; it needs components that can get and set their FMU state)",
                            names.join(" -> ")
                        ),
                    ));
                }
            }
        }
        if opts.loop_solver != LoopSolver::None {
            for (ci, comp) in comps.iter().enumerate() {
                if cyclic[ci] {
                    if let Some(&k) = comp.iter().find(|&&k| !self.units[k].can_rollback()) {
                        let names: Vec<&str> = comp.iter().map(|&k| self.units[k].name()).collect();
                        return Err(Error::unsupported(
                            &self.name,
                            format!(
                                "the loop through {} is iterated, which needs every component on it to save and restore its state: {}",
                                names.join(", "),
                                self.units[k].rollback_problem()
                            ),
                        ));
                    }
                }
            }
        }
        Ok(Plan {
            y_off,
            u_off,
            drive_off,
            drives,
            terms,
            components: comps,
            cyclic,
            any_feed: has_feed.iter().any(|&f| f),
            has_feed,
            algebraic,
        })
    }

    /// Runs from `opts.start_time` to `opts.stop_time`, calling `record(t, values)` at the
    /// start and at every output point with the values of [`signal_names`](Self::signal_names).
    /// On an error, everything recorded so far has been passed to `record`.
    pub fn run(
        &mut self,
        opts: &MasterOptions,
        record: &mut dyn FnMut(f64, &[f64]) -> Result<()>,
    ) -> Result<RunSummary> {
        let (t0, tf) = (opts.start_time, opts.stop_time);
        let mut run = self.start(opts)?;
        record(t0, run.values())?;
        let out_dt = opts.output_interval.unwrap_or(opts.step_size);
        let n_out = ((tf - t0) / out_dt - 1e-9).ceil().max(0.0) as u64;
        for k_out in 1..=n_out {
            let t_out = if k_out == n_out {
                tf
            } else {
                t0 + k_out as f64 * out_dt
            };
            if let Some(ts) = self.advance(&mut run, t_out, record)? {
                record(ts, run.values())?;
                break;
            }
            record(t_out, run.values())?;
        }
        self.finish()?;
        Ok(run.summary().clone())
    }

    /// Starts a run of `opts` (its stop time is the one the units are told): checks the
    /// options and the coupling, initializes the units and makes their values consistent at
    /// the start time. Advance it with [`advance`](Self::advance), end it with
    /// [`finish`](Self::finish). ([`run`](Self::run) does all three.)
    pub fn start(&mut self, opts: &MasterOptions) -> Result<Run> {
        let (t0, tf) = (opts.start_time, opts.stop_time);
        if !(t0.is_finite() && tf.is_finite() && tf >= t0) {
            return Err(Error::unsupported(
                &self.name,
                format!("[{t0}, {tf}] is not a time interval"),
            ));
        }
        if !(opts.step_size > 0.0 && opts.step_size.is_finite()) {
            return Err(Error::unsupported(
                &self.name,
                format!("step size {} must be finite and > 0", opts.step_size),
            ));
        }
        if opts.threads == 0 {
            return Err(Error::unsupported(
                &self.name,
                "the number of threads must be at least 1",
            ));
        }
        let plan = self.plan(opts)?;
        let rollback_all = self.units.iter().all(|u| u.can_rollback());
        if opts.step_control.is_some() && !rollback_all {
            let k = self.units.iter().position(|u| !u.can_rollback()).unwrap();
            return Err(Error::unsupported(
                &self.name,
                format!(
                    "step-size control needs rollback: {}",
                    self.units[k].rollback_problem()
                ),
            ));
        }
        let mut st = State {
            y: vec![0.0; *plan.y_off.last().unwrap()],
            u: vec![0.0; *plan.u_off.last().unwrap()],
            y_save: vec![0.0; *plan.y_off.last().unwrap()],
            y_big: Vec::new(),
            summary: RunSummary {
                final_time: t0,
                ..Default::default()
            },
            discarder: None,
            zero_inputs: false,
            y_prev: Vec::new(),
            row: Vec::new(),
            cursor: vec![0; self.units.len()],
            event_units: Vec::new(),
            par: None,
        };
        for (k, u) in self.units.iter_mut().enumerate() {
            u.record_events(opts.record_events);
            if opts.record_events && u.event_rows().is_some() {
                st.event_units.push(k);
            }
            u.input_starts(&mut st.u[plan.u_off[k]..plan.u_off[k + 1]]);
            u.enter_initialization(t0, Some(tf), opts.tolerance)?;
        }
        if !st.event_units.is_empty() {
            st.y_prev = st.y.clone();
            st.row = st.y.clone();
        }
        if opts.threads > 1 && opts.order == Order::Jacobi {
            st.par = self.parallel(opts.threads);
        }
        st.summary.threads = st.par.as_ref().map_or(1, |p| p.pool.threads());
        self.exchange(&plan, &mut st, t0, opts, true)?;
        for u in self.units.iter_mut() {
            u.exit_initialization()?;
        }
        self.exchange(&plan, &mut st, t0, opts, true)?;
        st.zero_inputs = opts.zero_initial_inputs;
        let save_each_step = rollback_all
            && (opts.step_control.is_some()
                || opts.retry_on_discard
                || opts.loop_solver != LoopSolver::None);
        Ok(Run {
            plan,
            st,
            opts: opts.clone(),
            t: t0,
            h: opts.step_size,
            rollback_all,
            save_each_step: save_each_step || opts.loop_solver != LoopSolver::None,
        })
    }

    /// Advances `run` to `target` in communication steps (of the run's step size, or as
    /// step-size control chooses; the last one ends on `target`), with the inputs of the
    /// external signals at the start of each step. With [`MasterOptions::record_events`],
    /// the event rows inside the steps go to `record` (the row at `target` is the caller's).
    /// Returns the time at which a unit stopped the run, if one did.
    pub fn advance(
        &mut self,
        run: &mut Run,
        target: f64,
        record: &mut dyn FnMut(f64, &[f64]) -> Result<()>,
    ) -> Result<Option<f64>> {
        let opts = run.opts.clone();
        let span = target - run.t;
        let snap = 1e-9 * span.max(run.t.abs() * 1e-3);
        while target - run.t > snap {
            let t = run.t;
            let mut hh = run.h.min(target - t);
            if let Some(sc) = opts.step_control {
                hh = hh.min(sc.max_step);
            }
            if run.save_each_step {
                for u in self.units.iter_mut() {
                    u.save(0)?;
                }
                run.st.y_save.copy_from_slice(&run.st.y);
            }
            let events = !run.st.event_units.is_empty();
            if events {
                run.st.y_prev.copy_from_slice(&run.st.y);
            }
            let mut retries = 0;
            let outcome = loop {
                let r = match opts.step_control {
                    None => self.step_all(&run.plan, &mut run.st, t, hh, &opts)?,
                    Some(sc) => {
                        let (r, err) = self.doubled_step(&run.plan, &mut run.st, t, hh, &opts)?;
                        if r == StepOutcome::Done && err > 1.0 {
                            let fac = (0.9 / err).clamp(0.2, 1.0);
                            let h_new = hh * fac;
                            if h_new < sc.min_step {
                                return Err(Error::unsupported(
                                    &self.name,
                                    format!(
                                        "step-size control at t = {t}: the error estimate {err:.3} needs a step below the minimum {:e}",
                                        sc.min_step
                                    ),
                                ));
                            }
                            self.rollback(&mut run.st)?;
                            run.st.summary.rejected_steps += 1;
                            hh = h_new;
                            continue;
                        }
                        if r == StepOutcome::Done {
                            run.h = (hh * (0.9 / err.max(1e-10)).clamp(0.2, 2.0)).min(sc.max_step);
                        }
                        r
                    }
                };
                match r {
                    StepOutcome::Discard => {
                        let who = run
                            .st
                            .discarder
                            .map(|k| format!("component '{}'", self.units[k].name()))
                            .unwrap_or_else(|| "a component".into());
                        if !(run.rollback_all && opts.retry_on_discard)
                            || retries >= opts.max_retries
                        {
                            return Err(Error::unsupported(
                                &self.name,
                                format!(
                                    "{who} discarded the step from t = {t} with h = {hh}{}",
                                    if run.rollback_all {
                                        format!(" {} times", retries + 1)
                                    } else {
                                        " and not every component can roll back to retry it".into()
                                    }
                                ),
                            ));
                        }
                        self.rollback(&mut run.st)?;
                        run.st.summary.rejected_steps += 1;
                        retries += 1;
                        hh *= 0.5;
                    }
                    r => break r,
                }
            };
            if let StepOutcome::Terminated(ts) = outcome {
                run.st.summary.stopped = true;
                run.st.summary.final_time = ts;
                if events {
                    self.record_event_rows(&run.plan, &mut run.st, ts, true, record)?;
                }
                run.t = ts;
                return Ok(Some(ts));
            }
            run.st.zero_inputs = false;
            let on_target = target - (t + hh) <= snap;
            run.t = if on_target { target } else { t + hh };
            run.st.summary.steps += 1;
            if events {
                self.record_event_rows(&run.plan, &mut run.st, run.t, on_target, record)?;
            }
            run.st.summary.final_time = run.t;
        }
        Ok(None)
    }

    /// Ends a run: terminates every unit.
    pub fn finish(&mut self) -> Result<()> {
        for u in self.units.iter_mut() {
            u.terminate()?;
        }
        Ok(())
    }

    /// Records the units' event rows of the step that ended at `t_end` in time order (each
    /// row holds the newest outputs of every unit), then forgets them. With `on_grid`, an
    /// event at `t_end` gets only its row before (the communication point's row follows).
    fn record_event_rows(
        &mut self,
        plan: &Plan,
        st: &mut State,
        t_end: f64,
        on_grid: bool,
        record: &mut dyn FnMut(f64, &[f64]) -> Result<()>,
    ) -> Result<()> {
        st.row.copy_from_slice(&st.y_prev);
        st.cursor.fill(0);
        loop {
            let mut next: Option<(usize, f64)> = None;
            for &k in &st.event_units {
                if let Some(r) = self.units[k].event_rows() {
                    if st.cursor[k] < r.len() {
                        let te = r.time(st.cursor[k]);
                        if next.is_none_or(|(_, b)| te < b) {
                            next = Some((k, te));
                        }
                    }
                }
            }
            let Some((k, te)) = next else { break };
            let r = self.units[k].event_rows().expect("a unit with rows");
            let j = st.cursor[k];
            let (c, d) = (plan.y_off[k], plan.y_off[k + 1]);
            st.row[c..d].copy_from_slice(r.before(j));
            record(te, &st.row)?;
            st.row[c..d].copy_from_slice(r.after(j));
            if !(on_grid && (t_end - te).abs() <= 1e-9 * (1.0 + t_end.abs())) {
                record(te, &st.row)?;
            }
            st.cursor[k] += 1;
        }
        for &k in &st.event_units {
            self.units[k].clear_event_rows();
        }
        Ok(())
    }

    fn rollback(&mut self, st: &mut State) -> Result<()> {
        for u in self.units.iter_mut() {
            u.restore(0)?;
        }
        st.y.copy_from_slice(&st.y_save);
        Ok(())
    }

    /// Step doubling: returns the outcome and the scaled error estimate.
    fn doubled_step(
        &mut self,
        plan: &Plan,
        st: &mut State,
        t: f64,
        h: f64,
        opts: &MasterOptions,
    ) -> Result<(StepOutcome, f64)> {
        let r = self.step_all(plan, st, t, h, opts)?;
        if r != StepOutcome::Done {
            return Ok((r, 0.0));
        }
        st.y_big.clear();
        st.y_big.extend_from_slice(&st.y);
        self.rollback(st)?;
        let r = self.step_all(plan, st, t, 0.5 * h, opts)?;
        if r != StepOutcome::Done {
            return Ok((r, 0.0));
        }
        let r = self.step_all(plan, st, t + 0.5 * h, 0.5 * h, opts)?;
        if r != StepOutcome::Done {
            return Ok((r, 0.0));
        }
        let tol = opts.step_control.map(|s| s.tolerance).unwrap_or(1e-6);
        let err =
            st.y.iter()
                .zip(&st.y_big)
                .map(|(a, b)| (a - b).abs() / (tol * h * (1.0 + a.abs())))
                .fold(0.0, f64::max);
        Ok((StepOutcome::Done, err))
    }

    /// Sets unit `k`'s driven inputs from the outputs and signals at `t` (inputs nothing
    /// drives hold their start values).
    #[inline]
    fn gather(&self, plan: &Plan, st: &mut State, k: usize, t: f64) {
        self.set_driven(plan, st, plan.drive_off[k]..plan.drive_off[k + 1], t);
    }

    /// Sets the driven inputs `plan.drives[range]` (of consecutive units) from the outputs
    /// and signals at `t`.
    #[inline]
    fn set_driven(&self, plan: &Plan, st: &mut State, range: std::ops::Range<usize>, t: f64) {
        for d in &plan.drives[range] {
            match *d {
                Drive::External { input, signal } => st.u[input] = (self.externals[signal].1)(t),
                Drive::Sum { input, .. } if st.zero_inputs => st.u[input] = 0.0,
                Drive::Sum { input, start, end } => {
                    let mut v = 0.0;
                    for &(src, f, o) in &plan.terms[start..end] {
                        v += f * st.y[src] + o;
                    }
                    st.u[input] = v;
                }
            }
        }
    }

    /// One step of unit `k` with its inputs as gathered: set them, step, read the outputs.
    #[inline]
    fn step_unit(
        &mut self,
        plan: &Plan,
        st: &mut State,
        k: usize,
        t: f64,
        h: f64,
    ) -> Result<StepOutcome> {
        let (a, b) = (plan.u_off[k], plan.u_off[k + 1]);
        let (c, d) = (plan.y_off[k], plan.y_off[k + 1]);
        unit_step(&mut *self.units[k], &st.u[a..b], &mut st.y[c..d], t, h)
    }

    /// The parallel stepping of a run on `threads` threads, if enough units may step on
    /// other threads for it to pay ([`MIN_PARALLEL_UNITS`]).
    fn parallel(&mut self, threads: usize) -> Option<Parallel> {
        let n = self.units.len();
        let (mut local, mut shared) = (Vec::new(), Vec::new());
        for (k, u) in self.units.iter_mut().enumerate() {
            if u.as_send().is_some() {
                shared.push(k);
            } else {
                local.push(k);
            }
        }
        if shared.len() < MIN_PARALLEL_UNITS {
            return None;
        }
        let pool = Pool::new(threads.min(shared.len()))?;
        let own = local.len();
        let order: Vec<usize> = local.into_iter().chain(shared).collect();
        let mut item_of = vec![0; n];
        for (i, &k) in order.iter().enumerate() {
            item_of[k] = i;
        }
        // Small chunks: a worker the system deschedules holds few units the others wait for.
        let chunk = ((n - own) / (16 * pool.threads())).max(1);
        Some(Parallel {
            pool,
            own,
            chunk,
            local: Vec::with_capacity(own),
            sendable: Vec::with_capacity(n - own),
            results: (0..n).map(|_| Ok(StepOutcome::Done)).collect(),
            order,
            item_of,
        })
    }

    /// Steps every unit on the pool (inputs gathered before); returns `false` when a unit
    /// no longer offers itself to other threads (the caller then steps serially).
    fn parallel_step(&mut self, plan: &Plan, st: &mut State, t: f64, h: f64) -> bool {
        let Some(par) = st.par.as_mut() else {
            return false;
        };
        par.local.clear();
        par.sendable.clear();
        let units = &mut self.units;
        for (i, &k) in par.order.iter().enumerate() {
            // Each unit once: the pointers are to distinct units.
            let u: &mut Box<dyn Unit> = &mut units[k];
            if i < par.own {
                par.local.push(&mut **u as *mut dyn Unit);
            } else {
                match u.as_send() {
                    Some(s) => par.sendable.push(s as *mut (dyn Unit + Send)),
                    None => return false,
                }
            }
        }
        let ctx = StepContext {
            plan,
            order: &par.order,
            own: par.own,
            local: par.local.as_ptr(),
            sendable: par.sendable.as_ptr(),
            u: st.u.as_ptr(),
            y: st.y.as_mut_ptr(),
            results: par.results.as_mut_ptr(),
            t,
            h,
        };
        let n = par.order.len();
        par.pool.run(par.own, n, par.chunk, &|i| ctx.run(i));
        true
    }

    #[inline]
    fn set_get(&mut self, plan: &Plan, st: &mut State, k: usize, t: f64) -> Result<()> {
        self.gather(plan, st, k, t);
        let (a, b) = (plan.u_off[k], plan.u_off[k + 1]);
        self.units[k].set_inputs(&st.u[a..b])?;
        let (c, d) = (plan.y_off[k], plan.y_off[k + 1]);
        self.units[k].get_outputs(&mut st.y[c..d])
    }

    /// Makes inputs and outputs consistent at time `t` (in component order; components with
    /// an algebraic loop are iterated).
    fn exchange(
        &mut self,
        plan: &Plan,
        st: &mut State,
        t: f64,
        opts: &MasterOptions,
        all: bool,
    ) -> Result<()> {
        for (ci, comp) in plan.components.iter().enumerate() {
            if !plan.algebraic[ci] {
                for &k in comp {
                    if all || plan.has_feed[k] {
                        self.set_get(plan, st, k, t)?;
                    }
                }
                continue;
            }
            // Iterate set/get (no stepping) until the outputs settle.
            let mut converged = false;
            let mut prev: Vec<f64> = Vec::new();
            for _ in 0..opts.max_loop_iterations {
                prev.clear();
                for &k in comp {
                    prev.extend_from_slice(&st.y[plan.y_off[k]..plan.y_off[k + 1]]);
                }
                for &k in comp {
                    self.set_get(plan, st, k, t)?;
                }
                st.summary.loop_iterations += 1;
                let mut j = 0;
                let mut diff: f64 = 0.0;
                for &k in comp {
                    for v in &st.y[plan.y_off[k]..plan.y_off[k + 1]] {
                        diff = diff.max((v - prev[j]).abs() / (1.0 + v.abs()));
                        j += 1;
                    }
                }
                if diff <= opts.loop_tolerance {
                    converged = true;
                    break;
                }
            }
            if !converged && opts.loop_solver == LoopSolver::FixedPoint {
                return Err(self.loop_error(
                    comp,
                    t,
                    "fixed-point iteration at a communication point",
                ));
            }
        }
        Ok(())
    }

    fn loop_error(&self, comp: &[usize], t: f64, what: &str) -> Error {
        let names: Vec<&str> = comp.iter().map(|&k| self.units[k].name()).collect();
        Error::unsupported(
            &self.name,
            format!(
                "the loop through {} did not converge at t = {t} ({what})",
                names.join(", ")
            ),
        )
    }

    /// One communication step of every unit from `t` to `t + h`.
    fn step_all(
        &mut self,
        plan: &Plan,
        st: &mut State,
        t: f64,
        h: f64,
        opts: &MasterOptions,
    ) -> Result<StepOutcome> {
        let mut outcome = StepOutcome::Done;
        let merge = |o: StepOutcome, outcome: &mut StepOutcome| match (o, *outcome) {
            (StepOutcome::Discard, _) => *outcome = StepOutcome::Discard,
            (StepOutcome::Terminated(ts), StepOutcome::Done) => {
                *outcome = StepOutcome::Terminated(ts)
            }
            (StepOutcome::Terminated(ts), StepOutcome::Terminated(t2)) => {
                *outcome = StepOutcome::Terminated(ts.min(t2))
            }
            _ => {}
        };
        if opts.order == Order::Jacobi {
            // Every unit's inputs from the outputs at t, then each unit steps on its own.
            self.set_driven(plan, st, 0..plan.drives.len(), t);
            if self.parallel_step(plan, st, t, h) {
                let par = st.par.as_mut().expect("parallel stepping");
                for k in 0..self.units.len() {
                    let r =
                        std::mem::replace(&mut par.results[par.item_of[k]], Ok(StepOutcome::Done));
                    let o = r?;
                    if o == StepOutcome::Discard {
                        st.discarder = Some(k);
                    }
                    merge(o, &mut outcome);
                }
            } else {
                for k in 0..self.units.len() {
                    let o = self.step_unit(plan, st, k, t, h)?;
                    if o == StepOutcome::Discard {
                        st.discarder = Some(k);
                    }
                    merge(o, &mut outcome);
                }
            }
        } else {
            for (ci, comp) in plan.components.iter().enumerate() {
                if plan.cyclic[ci] && opts.loop_solver != LoopSolver::None {
                    let o = self.implicit_step(plan, st, comp, t, h, opts)?;
                    merge(o, &mut outcome);
                    continue;
                }
                for &k in comp {
                    self.gather(plan, st, k, t);
                    let o = self.step_unit(plan, st, k, t, h)?;
                    if o == StepOutcome::Discard {
                        st.discarder = Some(k);
                    }
                    merge(o, &mut outcome);
                }
            }
        }
        if outcome == StepOutcome::Done && opts.consistent_outputs && plan.any_feed {
            self.exchange(plan, st, t + h, opts, false)?;
        }
        Ok(outcome)
    }

    /// Steps a component with a cycle implicitly: its units' inputs over the step are the
    /// coupling outputs at `t + h`, found by fixed-point or Newton iteration with rollback.
    fn implicit_step(
        &mut self,
        plan: &Plan,
        st: &mut State,
        comp: &[usize],
        t: f64,
        h: f64,
        opts: &MasterOptions,
    ) -> Result<StepOutcome> {
        // Unknowns: the outputs of the component's units.
        let idx: Vec<usize> = comp
            .iter()
            .flat_map(|&k| plan.y_off[k]..plan.y_off[k + 1])
            .collect();
        let m = idx.len();
        let mut w: Vec<f64> = idx.iter().map(|&i| st.y[i]).collect();
        let mut s = vec![0.0; m];
        // S(w): restore, set inputs from w (outputs of others as they are), step, read.
        let eval = |this: &mut Self,
                    st: &mut State,
                    w: &[f64],
                    out: &mut [f64],
                    first: bool|
         -> Result<StepOutcome> {
            if !first {
                for &k in comp {
                    this.units[k].restore(0)?;
                }
            }
            for (j, &i) in idx.iter().enumerate() {
                st.y[i] = w[j];
            }
            let mut outcome = StepOutcome::Done;
            for &k in comp {
                this.gather(plan, st, k, t + h);
                let (a, b) = (plan.u_off[k], plan.u_off[k + 1]);
                this.units[k].set_inputs(&st.u[a..b])?;
            }
            for &k in comp {
                match this.units[k].do_step(t, h)? {
                    StepOutcome::Done => {}
                    o => outcome = o,
                }
            }
            for &k in comp {
                let (c, d) = (plan.y_off[k], plan.y_off[k + 1]);
                this.units[k].get_outputs(&mut st.y[c..d])?;
            }
            for (j, &i) in idx.iter().enumerate() {
                out[j] = st.y[i];
            }
            Ok(outcome)
        };
        let mut first = true;
        for _ in 0..opts.max_loop_iterations {
            st.summary.loop_iterations += 1;
            let o = eval(self, st, &w, &mut s, first)?;
            first = false;
            if o != StepOutcome::Done {
                return Ok(o);
            }
            let res = s
                .iter()
                .zip(&w)
                .map(|(a, b)| (a - b).abs() / (1.0 + a.abs()))
                .fold(0.0, f64::max);
            if res <= opts.loop_tolerance {
                return Ok(StepOutcome::Done);
            }
            match opts.loop_solver {
                LoopSolver::Newton => {
                    // J = dS/dw by forward differences; solve (J - I) d = -(S - w).
                    let mut jac = nalgebra::DMatrix::<f64>::zeros(m, m);
                    let mut sp = vec![0.0; m];
                    for c in 0..m {
                        let dw = 1e-7 * (1.0 + w[c].abs());
                        let mut wp = w.clone();
                        wp[c] += dw;
                        eval(self, st, &wp, &mut sp, false)?;
                        for r in 0..m {
                            jac[(r, c)] = (sp[r] - s[r]) / dw;
                        }
                    }
                    for d in 0..m {
                        jac[(d, d)] -= 1.0;
                    }
                    let rhs =
                        nalgebra::DVector::from_iterator(m, s.iter().zip(&w).map(|(a, b)| b - a));
                    match jac.lu().solve(&rhs) {
                        Some(d) => {
                            for j in 0..m {
                                w[j] += d[j];
                            }
                        }
                        None => w.copy_from_slice(&s),
                    }
                }
                _ => w.copy_from_slice(&s),
            }
        }
        Err(self.loop_error(
            comp,
            t,
            &format!(
                "{} iterations of the step to t = {}",
                opts.max_loop_iterations,
                t + h
            ),
        ))
    }
}

/// A run in progress: made by [`CoSimulation::start`], advanced by
/// [`CoSimulation::advance`].
pub struct Run {
    plan: Plan,
    st: State,
    opts: MasterOptions,
    t: f64,
    /// The next step size (step-size control changes it).
    h: f64,
    rollback_all: bool,
    /// Whether the units are saved before each step (rollback for retries, step control,
    /// loops).
    save_each_step: bool,
}

impl Run {
    /// The time reached.
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The values of the signals ([`CoSimulation::signal_names`]) at [`time`](Self::time).
    pub fn values(&self) -> &[f64] {
        &self.st.y
    }
    /// What the run did so far.
    pub fn summary(&self) -> &RunSummary {
        &self.st.summary
    }
}

struct State {
    y: Vec<f64>,
    u: Vec<f64>,
    y_save: Vec<f64>,
    y_big: Vec<f64>,
    summary: RunSummary,
    discarder: Option<usize>,
    zero_inputs: bool,
    /// Event rows: the outputs at the step's start, the row being written, a cursor per unit.
    y_prev: Vec<f64>,
    row: Vec<f64>,
    cursor: Vec<usize>,
    /// The units that give event rows (none: no event work per step).
    event_units: Vec<usize>,
    /// Parallel stepping (Jacobi order, more than one thread).
    par: Option<Parallel>,
}

/// The fewest units that may step on other threads for a run to use its pool: a Jacobi step
/// of fewer small FMUs costs less than handing it out (a few hundred nanoseconds).
pub(crate) const MIN_PARALLEL_UNITS: usize = 8;

/// One unit's step: set the inputs, step, read the outputs (the outputs are read after a
/// discard or a stop too).
#[inline]
fn unit_step(unit: &mut dyn Unit, u: &[f64], y: &mut [f64], t: f64, h: f64) -> Result<StepOutcome> {
    unit.set_inputs(u)?;
    let o = unit.do_step(t, h)?;
    unit.get_outputs(y)?;
    Ok(o)
}

/// The pool and its tables: the units in item order (first those that stay on the calling
/// thread), and per item the last step's result.
struct Parallel {
    pool: Pool,
    order: Vec<usize>,
    /// Per unit: its item.
    item_of: Vec<usize>,
    /// Items `0..own` run on the calling thread.
    own: usize,
    chunk: usize,
    /// Per step: the units of items `0..own`, and of the others as `Send` objects.
    local: Vec<*mut dyn Unit>,
    sendable: Vec<*mut (dyn Unit + Send)>,
    results: Vec<Result<StepOutcome>>,
}

/// What a parallel step's items read and write: each item its own unit, its own inputs
/// (read) and outputs (written), and its own result slot.
struct StepContext<'a> {
    plan: &'a Plan,
    order: &'a [usize],
    own: usize,
    local: *const *mut dyn Unit,
    sendable: *const *mut (dyn Unit + Send),
    u: *const f64,
    y: *mut f64,
    results: *mut Result<StepOutcome>,
    t: f64,
    h: f64,
}

// SAFETY: items `0..own` (the `local` units, which may not be `Send`) run only on the calling
// thread (`Pool::run`); every other item's unit is `Send`. Item `i` touches only unit
// `order[i]`, its input and output ranges (disjoint between units, from the plan's offsets)
// and result slot `i`; the input buffer is only read while the items run, and the owner
// does not touch any of them until `Pool::run` returns, after every item finished.
unsafe impl Sync for StepContext<'_> {}

impl StepContext<'_> {
    fn run(&self, i: usize) {
        let k = self.order[i];
        let plan = self.plan;
        // SAFETY: see `impl Sync for StepContext`: unit `k` and its ranges belong to item
        // `i` alone while the items run; the pointers come from live vectors whose lengths
        // the plan's offsets index.
        unsafe {
            let unit: &mut dyn Unit = if i < self.own {
                &mut **self.local.add(i)
            } else {
                &mut **self.sendable.add(i - self.own)
            };
            let u = std::slice::from_raw_parts(
                self.u.add(plan.u_off[k]),
                plan.u_off[k + 1] - plan.u_off[k],
            );
            let y = std::slice::from_raw_parts_mut(
                self.y.add(plan.y_off[k]),
                plan.y_off[k + 1] - plan.y_off[k],
            );
            *self.results.add(i) = unit_step(unit, u, y, self.t, self.h);
        }
    }
}

/// The step results cross threads.
const _: fn() = || {
    fn send<T: Send>() {}
    send::<Result<StepOutcome>>();
};

/// Strongly connected components of the graph `succ`, sources first (Tarjan's algorithm
/// yields them sinks first).
fn tarjan(succ: &[Vec<usize>]) -> Vec<Vec<usize>> {
    struct T<'a> {
        succ: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(t: &mut T, v: usize) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on[v] = true;
        for k in 0..t.succ[v].len() {
            let w = t.succ[v][k];
            match t.index[w] {
                None => {
                    visit(t, w);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on[w] = false;
                comp.push(w);
                if w == v {
                    break;
                }
            }
            comp.sort_unstable();
            t.out.push(comp);
        }
    }
    let n = succ.len();
    let mut t = T {
        succ,
        index: vec![None; n],
        low: vec![0; n],
        on: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            visit(&mut t, v);
        }
    }
    t.out.reverse();
    t.out
}

#[cfg(test)]
mod tests {
    use super::tarjan;

    #[test]
    fn components_in_topological_order() {
        // 0 -> 1 <-> 2 -> 3
        let succ = vec![vec![1], vec![2], vec![1, 3], vec![]];
        assert_eq!(tarjan(&succ), vec![vec![0], vec![1, 2], vec![3]]);
    }
}
