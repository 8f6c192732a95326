//! One simulation of an FMU or an SSP in the master, from settings: what `drake simulate`,
//! `drake sweep` and the Python package run. A Co-Simulation FMU is an [`FmuUnit`]; a Model
//! Exchange FMU is an [`FmuSystem`] in a [`SystemUnit`] (the core simulator integrates it
//! between communication points); an SSP is its [`Ssp::cosimulation`]. All of them step in
//! the one communication-step loop, [`CoSimulation::run`].
//!
//! ```no_run
//! use drake_fmu::simulation::{Model, Settings};
//!
//! let model = Model::open("BouncingBall.fmu")?;
//! let settings = Settings { stop_time: Some(3.0), ..Settings::default() };
//! let mut run = model.prepare(&settings)?;
//! run.master.run(&run.options, &mut |t, y| {
//!     println!("{t} {y:?}");
//!     Ok(())
//! })?;
//! # Ok::<(), drake_fmu::import::Error>(())
//! ```

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use drake_core::SimulationOptions;

use crate::import::{
    Error, Fmu, FmuSystem, FmuSystemOptions, InstanceOptions, Interface, Result, StartValue,
};
use crate::master::{
    CoSimulation, FmuUnit, LoopSolver, MasterOptions, Order, StepControl, SystemUnit, Unit,
};
use crate::ssp::Ssp;

/// A model to simulate, opened (unpacked) once and instantiated per run: an FMU or an SSP.
#[derive(Clone, Debug)]
pub enum Model {
    /// An FMU (FMI 2.0 or 3.0).
    Fmu(Arc<Fmu>),
    /// An SSP (or a bare `.ssd`) run in the co-simulation master.
    Ssp(Arc<Ssp>),
}

/// Whether `path` names an SSP (`.ssp` or `.ssd`) rather than an FMU.
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp") || e.eq_ignore_ascii_case("ssd"))
}

/// Settings of one run; `None` takes the model's default experiment (else start 0, stop
/// start + 1, communication step (stop - start) / 500), as fmpy does.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Start time.
    pub start_time: Option<f64>,
    /// Stop time.
    pub stop_time: Option<f64>,
    /// Communication step and output interval.
    pub step_size: Option<f64>,
    /// Start values and parameters, `name` (SSP: `component.name`) and value.
    pub start_values: Vec<(String, StartValue)>,
    /// Input signals (SSP: columns named `component.input`).
    pub inputs: Option<Arc<InputTable>>,
    /// FMU interface (default: Co-Simulation when the FMU has it).
    pub interface: Option<Interface>,
    /// Stepping order of the master.
    pub order: Order,
    /// Solver of loops between components.
    pub loop_solver: LoopSolver,
    /// Step-size control with this tolerance.
    pub step_control: Option<f64>,
    /// Relative tolerance of the FMUs' solvers (see [`MasterOptions::tolerance`]).
    pub tolerance: Option<f64>,
    /// Record event instants of Model Exchange FMUs as fmpy does (rows before and after).
    pub record_events: bool,
    /// Variables to record besides the outputs (SSP: `component.name`).
    pub record: Vec<String>,
    /// Let the FMUs log and print their messages.
    pub log: bool,
    /// Threads stepping an SSP's components (see [`MasterOptions::threads`]; 1: serial).
    pub threads: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            start_time: None,
            stop_time: None,
            step_size: None,
            start_values: Vec::new(),
            inputs: None,
            interface: None,
            order: Order::GaussSeidel,
            loop_solver: LoopSolver::None,
            step_control: None,
            tolerance: None,
            record_events: true,
            record: Vec::new(),
            log: false,
            threads: 1,
        }
    }
}

/// A run ready to go: the master with its units, the names of the result columns (after
/// `time`) and the options to run it with. After a run that succeeded it can be made ready
/// for another run of the same model with other start values by [`Model::reprepare`].
pub struct Prepared {
    /// The master holding the model's instances.
    pub master: CoSimulation,
    /// The result columns after `time`, in fmpy's order.
    pub names: Vec<String>,
    /// The options of [`CoSimulation::run`].
    pub options: MasterOptions,
    /// What [`Model::reprepare`] checks: the FMU and the settings (start values aside) this
    /// was prepared for; `None` when it cannot be reset in place.
    reuse: Option<(Arc<Fmu>, Settings)>,
}

/// Whether runs with settings `a` and `b` differ in their start values at most (every field
/// named, so that a new field of [`Settings`] must be thought about here).
fn same_but_start_values(a: &Settings, b: &Settings) -> bool {
    let Settings {
        start_time,
        stop_time,
        step_size,
        start_values: _,
        inputs,
        interface,
        order,
        loop_solver,
        step_control,
        tolerance,
        record_events,
        record,
        log,
        threads,
    } = a;
    let bits = |x: &Option<f64>| x.map(f64::to_bits);
    bits(start_time) == bits(&b.start_time)
        && bits(stop_time) == bits(&b.stop_time)
        && bits(step_size) == bits(&b.step_size)
        && match (inputs, &b.inputs) {
            (None, None) => true,
            (Some(x), Some(y)) => Arc::ptr_eq(x, y),
            _ => false,
        }
        && *interface == b.interface
        && *order == b.order
        && *loop_solver == b.loop_solver
        && bits(step_control) == bits(&b.step_control)
        && bits(tolerance) == bits(&b.tolerance)
        && *record_events == b.record_events
        && *record == b.record
        && *log == b.log
        && *threads == b.threads
}

impl Model {
    /// Opens the FMU or SSP at `path` (an SSP by its extension, `.ssp` or `.ssd`).
    pub fn open(path: impl AsRef<Path>) -> Result<Model> {
        let path = path.as_ref();
        Ok(if is_ssp(path) {
            Model::Ssp(Arc::new(Ssp::open(path)?))
        } else {
            Model::Fmu(Fmu::open(path)?)
        })
    }

    /// The file the model came from.
    pub fn path(&self) -> &Path {
        match self {
            Model::Fmu(f) => f.path(),
            Model::Ssp(s) => s.path(),
        }
    }

    /// Whether instances of the model may run at the same time in one process (an FMU whose
    /// description says `canBeInstantiatedOnlyOncePerProcess` may not).
    pub fn parallel_instances(&self) -> bool {
        match self {
            Model::Fmu(f) => !once_per_process(f),
            Model::Ssp(s) => s.components().iter().all(|c| !once_per_process(&c.fmu)),
        }
    }

    /// Checks that `name` is a variable of the model (SSP: `component.variable`), with the
    /// error a run would give.
    pub fn check_variable(&self, name: &str) -> Result<()> {
        match self {
            Model::Fmu(f) => f.variable_or_err(name).map(|_| ()),
            Model::Ssp(s) => {
                let unknown = |message: String| Error::Settings {
                    path: s.path().to_path_buf(),
                    message,
                };
                let (c, var) = name.split_once('.').ok_or_else(|| {
                    unknown(format!(
                        "'{name}': in an SSP name variables as component.variable"
                    ))
                })?;
                let comp = s
                    .components()
                    .iter()
                    .find(|k| k.name == c)
                    .ok_or_else(|| unknown(format!("'{name}': no component '{c}'")))?;
                comp.fmu.variable_or_err(var).map(|_| ())
            }
        }
    }

    /// The start and stop time of a run with `settings`.
    pub fn times(&self, settings: &Settings) -> Result<(f64, f64)> {
        let (d0, d1) = match self {
            Model::Fmu(f) => {
                let de = f.model_description().default_experiment.as_ref();
                (de.and_then(|d| d.start_time), de.and_then(|d| d.stop_time))
            }
            Model::Ssp(s) => s.default_experiment(),
        };
        let t0 = settings.start_time.or(d0).unwrap_or(0.0);
        let tf = settings.stop_time.or(d1).unwrap_or(t0 + 1.0);
        if tf <= t0 || tf.is_nan() || t0.is_nan() {
            return Err(Error::Settings {
                path: self.path().to_path_buf(),
                message: format!("stop time {tf} must be after the start time {t0}"),
            });
        }
        Ok((t0, tf))
    }

    /// A new instance of the model (of each component for an SSP) in a master, set up for
    /// `settings`.
    pub fn prepare(&self, settings: &Settings) -> Result<Prepared> {
        match self {
            Model::Fmu(f) => prepare_fmu(f, settings),
            Model::Ssp(s) => prepare_ssp(s, settings),
        }
    }

    /// Makes `prepared` (from [`prepare`](Self::prepare) of this model, whose run succeeded
    /// or has not started) ready for a run with `settings` without a new instance: the FMU
    /// is reset (`fmi2Reset` / `fmi3Reset`) and gets `settings`' start values in its
    /// initialization, the same code a new instance goes through, so the run gives the same
    /// results bit for bit as one of `prepare(settings)` (as long as the FMU's reset
    /// restores everything, which the FMI standard asks of it).
    ///
    /// `Ok(false)` when `prepared` cannot be reused for `settings`: another model, settings
    /// that differ in more than start values, a Model Exchange FMU (its `FmuSystem`
    /// initializes when it is built) or an SSP (its components are not reset); an error when
    /// the FMU fails to reset. In both cases drop `prepared` and [`prepare`](Self::prepare)
    /// anew. After a run that failed, do not call this: prepare anew.
    pub fn reprepare(&self, prepared: &mut Prepared, settings: &Settings) -> Result<bool> {
        let Some((fmu, base)) = &prepared.reuse else {
            return Ok(false);
        };
        let same_model = matches!(self, Model::Fmu(f) if Arc::ptr_eq(f, fmu));
        if !same_model || !same_but_start_values(base, settings) {
            return Ok(false);
        }
        // Not reusable again unless the reset succeeds.
        let reuse = prepared.reuse.take();
        if !prepared.master.reset_unit(0, &settings.start_values)? {
            return Ok(false);
        }
        prepared.reuse = reuse;
        Ok(true)
    }
}

fn once_per_process(f: &Fmu) -> bool {
    let md = f.model_description();
    let cs = md
        .co_simulation
        .as_ref()
        .is_some_and(|c| c.can_be_instantiated_only_once_per_process);
    let me = md
        .model_exchange
        .as_ref()
        .is_some_and(|m| m.can_be_instantiated_only_once_per_process);
    cs || me
}

fn master_options(s: &Settings, t0: f64, tf: f64, h: f64) -> MasterOptions {
    MasterOptions {
        start_time: t0,
        stop_time: tf,
        step_size: h,
        order: s.order,
        loop_solver: s.loop_solver,
        step_control: s.step_control.map(|tol| StepControl {
            tolerance: tol,
            min_step: 1e-9 * (tf - t0).max(1.0),
            max_step: h,
        }),
        output_interval: s.step_control.map(|_| h),
        tolerance: s.tolerance,
        record_events: s.record_events,
        threads: s.threads,
        ..Default::default()
    }
}

fn instance_options(s: &Settings) -> InstanceOptions {
    InstanceOptions {
        logging: s.log,
        echo_log: s.log,
        visible: false,
    }
}

fn prepare_fmu(fmu: &Arc<Fmu>, s: &Settings) -> Result<Prepared> {
    let path = fmu.path().to_path_buf();
    let md = fmu.model_description();
    let de = md.default_experiment.clone().unwrap_or_default();
    let (t0, tf) = Model::Fmu(fmu.clone()).times(s)?;
    let h = s.step_size.or(de.step_size).unwrap_or((tf - t0) / 500.0);
    check_step(&path, h)?;
    let interface = s.interface.unwrap_or_else(|| fmu.default_interface());
    if !fmu.supports(interface) {
        return Err(Error::Settings {
            path,
            message: format!("the FMU does not support {interface}"),
        });
    }
    let inst = instance_options(s);
    // One communication-step loop for both interfaces: a Co-Simulation FMU steps itself, a
    // Model Exchange FMU is a system the core simulator advances inside a unit. Only the
    // Co-Simulation unit sets its start values in the master's initialization (which a
    // reset unit goes through again); the Model Exchange system initializes when built.
    let reuse = (interface == Interface::CoSimulation).then(|| {
        let mut base = s.clone();
        base.start_values.clear();
        (fmu.clone(), base)
    });
    let (unit, names): (Box<dyn Unit>, Vec<String>) = match interface {
        Interface::CoSimulation => {
            let unit = FmuUnit::new(
                fmu,
                &md.model_name,
                s.start_values.clone(),
                &s.record,
                &inst,
            )?;
            let names = unit.outputs().iter().map(|p| p.name.clone()).collect();
            (Box::new(unit), names)
        }
        Interface::ModelExchange => {
            let sys = FmuSystem::new(
                fmu,
                &FmuSystemOptions {
                    interface: Some(Interface::ModelExchange),
                    start_time: Some(t0),
                    stop_time: Some(tf),
                    tolerance: s.tolerance,
                    start_values: s.start_values.clone(),
                    extra_outputs: s.record.clone(),
                    instance: inst,
                    ..Default::default()
                },
            )?;
            let names = sys.outputs().iter().map(|p| p.name.clone()).collect();
            let u0 = sys.input_starts().to_vec();
            let tol = s.tolerance.or(de.tolerance).unwrap_or(1e-6);
            let mut so = SimulationOptions::with_tolerance(tol);
            so.max_step = h;
            let unit = SystemUnit::new(&md.model_name, Box::new(sys), so, false)?
                .with_input_starts(&u0)?;
            (Box::new(unit), names)
        }
    };
    let mut m = CoSimulation::new(&path);
    let k = m.add(unit)?;
    if let Some(table) = &s.inputs {
        for (j, name) in table.names.iter().enumerate() {
            let t = table.clone();
            m.drive(k, name, Box::new(move |time| t.value(j, time)))
                .map_err(|e| table.context(e))?;
        }
    }
    Ok(Prepared {
        master: m,
        names,
        options: master_options(s, t0, tf, h),
        reuse,
    })
}

fn check_step(path: &Path, h: f64) -> Result<()> {
    if h > 0.0 && h.is_finite() {
        Ok(())
    } else {
        Err(Error::Settings {
            path: path.to_path_buf(),
            message: format!("the communication step size {h} must be positive"),
        })
    }
}

fn prepare_ssp(ssp: &Arc<Ssp>, s: &Settings) -> Result<Prepared> {
    let path = ssp.path().to_path_buf();
    if s.interface == Some(Interface::ModelExchange) {
        return Err(Error::Settings {
            path,
            message: "an SSP runs in the co-simulation master (--interface cs)".into(),
        });
    }
    let (t0, tf) = Model::Ssp(ssp.clone()).times(s)?;
    let h = s.step_size.unwrap_or((tf - t0) / 500.0);
    check_step(&path, h)?;
    let split = |name: &str, what: &str| -> Result<(String, String)> {
        name.split_once('.')
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .ok_or_else(|| Error::Settings {
                path: path.clone(),
                message: format!("{what} '{name}': in an SSP name variables as component.variable"),
            })
    };
    let mut overrides = Vec::new();
    for (n, v) in &s.start_values {
        let (c, var) = split(n, "--start")?;
        overrides.push((c, var, v.clone()));
    }
    let mut extra: HashMap<String, Vec<String>> = HashMap::new();
    for r in &s.record {
        let (c, var) = split(r, "--record")?;
        extra.entry(c).or_default().push(var);
    }
    let mut m = ssp.cosimulation(&overrides, &extra, &instance_options(s))?;
    if let Some(table) = &s.inputs {
        for (j, name) in table.names.iter().enumerate() {
            let (c, var) = split(name, "input column")?;
            let k = m.unit_index(&c).ok_or_else(|| Error::Settings {
                path: table.source.clone(),
                message: format!("input column '{name}': no component '{c}'"),
            })?;
            let t = table.clone();
            m.drive(k, &var, Box::new(move |time| t.value(j, time)))
                .map_err(|e| table.context(e))?;
        }
    }
    let names = m.signal_names();
    Ok(Prepared {
        master: m,
        names,
        options: master_options(s, t0, tf, h),
        reuse: None,
    })
}

/// An input table, interpolated linearly (held outside its span): from a CSV file with a
/// `time` column first, or from columns.
#[derive(Clone, Debug)]
pub struct InputTable {
    /// Column names (after `time`).
    pub names: Vec<String>,
    /// Where the table came from (a file, or a description such as `input`), for errors.
    pub source: PathBuf,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

impl InputTable {
    /// A table of signals `names` sampled at `times` (non-decreasing, at least one row),
    /// `columns[k][j]` the value of signal `k` at `times[j]`; `source` names it in errors.
    pub fn new(
        source: impl Into<PathBuf>,
        names: Vec<String>,
        times: Vec<f64>,
        columns: Vec<Vec<f64>>,
    ) -> Result<InputTable> {
        let source = source.into();
        let bad = |message: String| Error::Settings {
            path: source.clone(),
            message,
        };
        if times.is_empty() {
            return Err(bad("no rows".into()));
        }
        if names.len() != columns.len() {
            return Err(bad(format!(
                "{} names for {} columns",
                names.len(),
                columns.len()
            )));
        }
        if let Some(c) = columns.iter().position(|c| c.len() != times.len()) {
            return Err(bad(format!(
                "column '{}' has {} values for {} times",
                names[c],
                columns[c].len(),
                times.len()
            )));
        }
        if let Some(j) = times.windows(2).position(|w| w[1] < w[0] || w[1].is_nan()) {
            return Err(bad(format!(
                "row {}: time goes backwards (or is not a number)",
                j + 2
            )));
        }
        Ok(InputTable {
            names,
            source,
            times,
            columns,
        })
    }

    /// Reads `path` (a header with `time` first, then one column per signal).
    pub fn read(path: &Path) -> Result<InputTable> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::file(path, format!("cannot read: {e}")))?;
        let mut lines = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| Error::file(path, "empty file"))?
            .split(',')
            .map(|s| s.trim().trim_matches('"').to_string())
            .collect();
        if header.first().map(|s| s.as_str()) != Some("time") {
            return Err(Error::file(
                path,
                format!(
                    "the first column must be \"time\" (got \"{}\")",
                    header.first().map(String::as_str).unwrap_or_default()
                ),
            ));
        }
        let mut times = Vec::new();
        let mut columns = vec![Vec::new(); header.len() - 1];
        for (k, l) in lines.enumerate() {
            let vals: Vec<&str> = l.split(',').collect();
            if vals.len() != header.len() {
                return Err(Error::file(
                    path,
                    format!(
                        "line {}: {} values for {} columns",
                        k + 2,
                        vals.len(),
                        header.len()
                    ),
                ));
            }
            let parse = |s: &str| -> Result<f64> {
                s.trim().parse::<f64>().map_err(|_| {
                    Error::file(path, format!("line {}: '{s}' is not a number", k + 2))
                })
            };
            let t = parse(vals[0])?;
            if times.last().is_some_and(|&p| t < p) {
                return Err(Error::file(
                    path,
                    format!("line {}: time goes backwards", k + 2),
                ));
            }
            times.push(t);
            for (c, v) in columns.iter_mut().zip(&vals[1..]) {
                c.push(parse(v)?);
            }
        }
        if times.is_empty() {
            return Err(Error::file(path, "no rows"));
        }
        Ok(InputTable {
            names: header[1..].to_vec(),
            source: path.to_path_buf(),
            times,
            columns,
        })
    }

    /// Signal `k` at time `t`.
    pub fn value(&self, k: usize, t: f64) -> f64 {
        let (ts, c) = (&self.times, &self.columns[k]);
        if t <= ts[0] {
            return c[0];
        }
        if t >= ts[ts.len() - 1] {
            return c[c.len() - 1];
        }
        let j = ts.partition_point(|&x| x <= t);
        let (ta, tb) = (ts[j - 1], ts[j]);
        if tb == ta {
            return c[j];
        }
        c[j - 1] + (c[j] - c[j - 1]) * (t - ta) / (tb - ta)
    }

    /// `e` (about driving an input from this table) with the table named.
    fn context(&self, e: Error) -> Error {
        Error::Settings {
            path: self.source.clone(),
            message: format!("input: {e}"),
        }
    }
}

/// Parses `name=value` (a number, `true`/`false`, or text), the CLI's `--start`.
pub fn parse_start(s: &str) -> Result<(String, StartValue)> {
    let Some((n, v)) = s.split_once('=') else {
        return Err(Error::Settings {
            path: PathBuf::from("--start"),
            message: format!("'{s}': expected NAME=VALUE"),
        });
    };
    Ok((n.trim().to_string(), start_value(v)))
}

/// A start value from text: a number, `true`/`false` (1/0), or text.
pub fn start_value(v: &str) -> StartValue {
    let v = v.trim();
    match v.parse::<f64>() {
        Ok(x) => StartValue::Number(x),
        Err(_) => match v {
            "true" => StartValue::Number(1.0),
            "false" => StartValue::Number(0.0),
            _ => StartValue::Text(v.to_string()),
        },
    }
}
