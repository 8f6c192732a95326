//! `drake_fmu._native`: the Python package's native module. It holds no algorithm of its own:
//! a simulation is `drake_fmu::simulation` (what `drake simulate` runs), a sweep is
//! `drake_sweep` (what `drake sweep` runs), an export is `drake_cli::export`, LQR is
//! `drake_core::controllers::lqr`. Errors become `drake_fmu.DrakeError` with the CLI's
//! message (`{:#}` of the same error chain); the GIL is released while models run.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};

use drake_fmu::import::{Interface, StartValue};
use drake_fmu::simulation::{InputTable, Model, Settings};
use drake_sweep::{Grid, Progress, Reduce, Sample, Spec};

create_exception!(
    _native,
    DrakeError,
    PyException,
    "An error of drake (a malformed FMU, an unknown variable, a failed run): the message is the `drake` command's."
);

fn err(e: impl Into<anyhow::Error>) -> PyErr {
    DrakeError::new_err(format!("{:#}", e.into()))
}

/// An FMU or SSP opened (unpacked) once, to simulate or sweep many times.
#[pyclass(name = "Model", module = "drake_fmu._native", frozen)]
struct PyModel {
    model: Model,
}

/// An input table from Python: names, times, one column per name.
type Input = (Vec<String>, Vec<f64>, Vec<Vec<f64>>);

/// A float matrix for Python.
type Matrix<'py> = Bound<'py, PyArray2<f64>>;

/// Start values from a Python dict: numbers, booleans and strings.
fn start_values(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, StartValue)>> {
    let Some(d) = d else { return Ok(Vec::new()) };
    d.iter()
        .map(|(k, v)| {
            let name: String = k.extract()?;
            let value = if v.is_instance_of::<PyBool>() {
                StartValue::Number(if v.extract::<bool>()? { 1.0 } else { 0.0 })
            } else if let Ok(x) = v.extract::<f64>() {
                StartValue::Number(x)
            } else if let Ok(s) = v.extract::<String>() {
                StartValue::Text(s)
            } else {
                return Err(DrakeError::new_err(format!(
                    "start value '{name}': expected a number, a bool or a str"
                )));
            };
            Ok((name, value))
        })
        .collect()
}

fn interface(fmi_type: Option<&str>) -> PyResult<Option<Interface>> {
    match fmi_type {
        None => Ok(None),
        Some("CoSimulation") => Ok(Some(Interface::CoSimulation)),
        Some("ModelExchange") => Ok(Some(Interface::ModelExchange)),
        Some(t) => Err(DrakeError::new_err(format!(
            "fmi_type '{t}': expected 'CoSimulation' or 'ModelExchange'"
        ))),
    }
}

/// `d[key]`, absent or None as `None`.
fn get<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>> {
    match d.get_item(key)? {
        Some(v) if !v.is_none() => Ok(Some(v.extract().map_err(Into::into)?)),
        _ => Ok(None),
    }
}

/// The settings of `simulate` and `sweep` from a dict with the keys of `drake_fmu.simulate`
/// (`start_time`, `stop_time`, `output_interval`, `start_values`, `fmi_type`,
/// `relative_tolerance`, `record_events`), and the input table.
fn settings(d: &Bound<'_, PyDict>, input: Option<Input>) -> PyResult<Settings> {
    let start: Option<Bound<'_, PyDict>> = get(d, "start_values")?;
    Ok(Settings {
        start_time: get(d, "start_time")?,
        stop_time: get(d, "stop_time")?,
        step_size: get(d, "output_interval")?,
        start_values: start_values(start.as_ref())?,
        inputs: input
            .map(|(names, times, columns)| InputTable::new("input", names, times, columns))
            .transpose()
            .map_err(err)?
            .map(Arc::new),
        interface: interface(get::<String>(d, "fmi_type")?.as_deref())?,
        tolerance: get(d, "relative_tolerance")?,
        record_events: get(d, "record_events")?.unwrap_or(true),
        ..Settings::default()
    })
}

/// Runs one simulation: the result column names (after `time`) and the rows `[t, y...]`.
fn run(model: &Model, settings: &Settings) -> anyhow::Result<(Vec<String>, Vec<f64>)> {
    let mut p = model.prepare(settings)?;
    let width = p.names.len() + 1;
    let mut data = Vec::new();
    p.master
        .run(&p.options, &mut |t, y| {
            data.push(t);
            data.extend_from_slice(y);
            Ok(())
        })
        .map_err(|e| {
            anyhow::Error::from(e).context(drake_cli::simulate::run_context(model.path()))
        })?;
    debug_assert_eq!(data.len() % width, 0);
    Ok((p.names, data))
}

type Columns<'py> = (Vec<String>, Bound<'py, PyArray2<f64>>);

fn to_array<'py>(py: Python<'py>, names: Vec<String>, data: Vec<f64>) -> PyResult<Columns<'py>> {
    let width = names.len() + 1;
    let rows = data.len() / width;
    let a = Array2::from_shape_vec((rows, width), data).map_err(|e| err(anyhow::anyhow!(e)))?;
    Ok((names, a.into_pyarray(py)))
}

#[pymethods]
impl PyModel {
    /// Opens the FMU or SSP at `filename`.
    #[new]
    fn new(py: Python<'_>, filename: PathBuf) -> PyResult<Self> {
        let model = py.detach(|| Model::open(&filename)).map_err(err)?;
        Ok(PyModel { model })
    }

    /// The file the model came from.
    #[getter]
    fn filename(&self) -> PathBuf {
        self.model.path().to_path_buf()
    }

    /// One run with the settings `options` (the keyword arguments of `drake_fmu.simulate`)
    /// and the input table: `(names, rows)` with `rows[:, 0]` the time.
    #[pyo3(signature = (options, input=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        options: &Bound<'py, PyDict>,
        input: Option<Input>,
    ) -> PyResult<Columns<'py>> {
        let s = settings(options, input)?;
        let (names, data) = py.detach(|| run(&self.model, &s)).map_err(err)?;
        to_array(py, names, data)
    }

    /// The number of runs of the sweep `spec` (a dict: see `drake_fmu.sweep`).
    fn sweep_size(&self, spec: &Bound<'_, PyDict>) -> PyResult<usize> {
        Ok(sweep_spec(spec)?.num_runs())
    }

    /// Runs `start..stop` of the sweep `spec` on `jobs` threads: a dict of columns (`run`,
    /// the variables, the outputs as float arrays, `error` as a list of str or None).
    #[pyo3(signature = (spec, start, stop, jobs=0, progress=false))]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        spec: &Bound<'py, PyDict>,
        start: usize,
        stop: usize,
        jobs: usize,
        progress: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let spec = sweep_spec(spec)?;
        let n = spec.num_runs();
        if start > stop || stop > n {
            return Err(DrakeError::new_err(format!(
                "runs {start}..{stop}: the sweep has runs 0..{n}"
            )));
        }
        let bar = if progress {
            Progress::Bar
        } else {
            Progress::Hidden
        };
        let path = self.model.path().to_path_buf();
        let table = py
            .detach(|| drake_sweep::run(&self.model, &spec, start..stop, jobs, bar))
            .map_err(|e| {
                err(anyhow::Error::from(e).context(format!("sweeping {}", path.display())))
            })?;
        let out = PyDict::new(py);
        let runs: Vec<i64> = table.rows.iter().map(|r| r.run as i64).collect();
        out.set_item("run", PyArray1::from_vec(py, runs))?;
        for (k, name) in table.parameter_names.iter().enumerate() {
            let col: Vec<f64> = table.rows.iter().map(|r| r.parameters[k]).collect();
            out.set_item(name, PyArray1::from_vec(py, col))?;
        }
        for (k, name) in table.output_names.iter().enumerate() {
            let col: Vec<f64> = table.rows.iter().map(|r| r.outputs[k]).collect();
            out.set_item(name, PyArray1::from_vec(py, col))?;
        }
        let errors: Vec<Option<String>> = table.rows.iter().map(|r| r.error.clone()).collect();
        out.set_item("error", PyList::new(py, errors)?)?;
        Ok(out)
    }

    /// Linearizes the FMU (Model Exchange) about state `x` and input `u` at time `t`
    /// (defaults: its initial state and input start values): a dict with `A`, `B`, `C`, `D`
    /// and the `states`, `inputs`, `outputs` names.
    #[pyo3(signature = (options, x=None, u=None, t=0.0))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        options: &Bound<'py, PyDict>,
        x: Option<Vec<f64>>,
        u: Option<Vec<f64>>,
        t: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = settings(options, None)?;
        let opts = drake_core::analysis::linearization::LinearizeOptions {
            t,
            ..Default::default()
        };
        let l = py
            .detach(|| {
                let sys = fmu_system(&self.model, &s)?;
                let (x, u) = point(&sys, t, x, u)?;
                anyhow::Ok(drake_core::analysis::linearization::linearize(
                    &sys, &x, &u, &opts,
                )?)
            })
            .map_err(err)?;
        let out = PyDict::new(py);
        for (k, m) in [("A", &l.a), ("B", &l.b), ("C", &l.c), ("D", &l.d)] {
            out.set_item(k, matrix(py, m))?;
        }
        out.set_item("states", l.states)?;
        out.set_item("inputs", l.inputs)?;
        out.set_item("outputs", l.outputs)?;
        Ok(out)
    }

    /// A fixed point of the FMU (Model Exchange) from the guess `x` (default its initial
    /// state) with the input held at `u`: a dict with `x`, `u`, `states`, `residual`.
    #[pyo3(signature = (options, x=None, u=None))]
    fn fixed_point<'py>(
        &self,
        py: Python<'py>,
        options: &Bound<'py, PyDict>,
        x: Option<Vec<f64>>,
        u: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = settings(options, None)?;
        let opts = drake_core::analysis::fixed_point::FixedPointOptions::default();
        let (f, nc) = py
            .detach(|| {
                use drake_core::System;
                let sys = fmu_system(&self.model, &s)?;
                let (x, u) = point(&sys, 0.0, x, u)?;
                let f = drake_core::analysis::fixed_point::find_fixed_point(&sys, &x, &u, &opts)?;
                anyhow::Ok((f, sys.num_continuous_states()))
            })
            .map_err(err)?;
        // The continuous states (the FMU's bookkeeping discrete states come first).
        let first = f.x.len() - nc;
        let out = PyDict::new(py);
        out.set_item("x", PyArray1::from_vec(py, f.x[first..].to_vec()))?;
        out.set_item("u", PyArray1::from_vec(py, f.u))?;
        out.set_item("states", f.states[first..].to_vec())?;
        out.set_item("residual", f.residual)?;
        Ok(out)
    }
}

/// A sweep from a dict with the keys of `drake_fmu.sweep` (variables in the CLI's syntax).
fn sweep_spec(d: &Bound<'_, PyDict>) -> PyResult<Spec> {
    let grid: Vec<String> = get(d, "grid")?.unwrap_or_default();
    let sample: Vec<String> = get(d, "sample")?.unwrap_or_default();
    let settings = settings(d, None)?;
    let samples: usize = get(d, "samples")?.unwrap_or(1);
    if samples == 0 {
        return Err(DrakeError::new_err(
            "samples 0: a sweep needs at least one draw per grid point",
        ));
    }
    Ok(Spec {
        settings,
        grid: grid
            .iter()
            .map(|g| Grid::parse(g))
            .collect::<Result<_, _>>()
            .map_err(err)?,
        sample: sample
            .iter()
            .map(|s| Sample::parse(s))
            .collect::<Result<_, _>>()
            .map_err(err)?,
        samples,
        seed: get(d, "seed")?.unwrap_or(0),
        seed_parameter: get(d, "seed_parameter")?,
        outputs: get(d, "outputs")?.unwrap_or_default(),
        reduce: Reduce::parse(&get::<String>(d, "reduce")?.unwrap_or_else(|| "final".into()))
            .map_err(err)?,
        fresh_instances: get(d, "fresh_instances")?.unwrap_or(false),
    })
}

/// Runs `drake export ARGS...` (the compiler-free kinds): the FMUs written.
#[pyfunction]
fn export(py: Python<'_>, args: Vec<String>) -> PyResult<Vec<PathBuf>> {
    use clap::Parser;
    let argv = ["drake".to_string(), "export".to_string()]
        .into_iter()
        .chain(args);
    let cli = drake_cli::Cli::try_parse_from(argv).map_err(|e| err(anyhow::anyhow!("{e}")))?;
    let drake_cli::Command::Export(a) = cli.command else {
        return Err(DrakeError::new_err("not an export"));
    };
    if a.manifest_path.is_some() {
        return Err(DrakeError::new_err(
            "--manifest-path builds a user crate with cargo: use the drake command",
        ));
    }
    let mut written = Vec::new();
    py.detach(|| {
        drake_cli::export::export(&a, &mut |fmu: &Path, _| written.push(fmu.to_path_buf()))
    })
    .map_err(err)?;
    Ok(written)
}

/// Continuous LQR for `xdot = A x + B u` with cost `x'Qx + u'Ru + 2x'Nu`: `(K, S)`.
#[pyfunction]
#[pyo3(signature = (a, b, q, r, n=None))]
fn lqr<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
    n: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<(Matrix<'py>, Matrix<'py>)> {
    let m = |x: &PyReadonlyArray2<'py, f64>| {
        let v = x.as_array();
        let (rows, cols) = v.dim();
        nalgebra::DMatrix::from_fn(rows, cols, |i, j| v[[i, j]])
    };
    let n = n.as_ref().map(m);
    let d =
        drake_core::controllers::lqr(&m(&a), &m(&b), &m(&q), &m(&r), n.as_ref()).map_err(err)?;
    Ok((matrix(py, &d.k), matrix(py, &d.s)))
}

/// The FMU `model` as a Model Exchange system with `options`' start values (what the
/// analysis tools take).
fn fmu_system(model: &Model, s: &Settings) -> anyhow::Result<drake_fmu::import::FmuSystem> {
    let Model::Fmu(fmu) = model else {
        anyhow::bail!(
            "{}: linearize and fixed_point take an FMU (with Model Exchange), not an SSP",
            model.path().display()
        );
    };
    Ok(drake_fmu::import::FmuSystem::new(
        fmu,
        &drake_fmu::import::FmuSystemOptions {
            interface: Some(Interface::ModelExchange),
            start_values: s.start_values.clone(),
            ..Default::default()
        },
    )?)
}

/// The full state of an analysis (the FMU's bookkeeping discrete states, then the continuous
/// states: its initial state at `t`, the continuous part replaced by `x` when given) and the
/// input (`u`, else the input start values).
fn point(
    sys: &drake_fmu::import::FmuSystem,
    t: f64,
    x: Option<Vec<f64>>,
    u: Option<Vec<f64>>,
) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    use drake_core::System;
    let u = u.unwrap_or_else(|| sys.input_starts().to_vec());
    let (n, nc) = (sys.num_states(), sys.num_continuous_states());
    let mut full = vec![0.0; n];
    sys.initial_state(t, &u, &mut full);
    if let Some(x) = x {
        if x.len() != nc {
            anyhow::bail!(
                "{}: x has {} values, the FMU has {nc} continuous states ({})",
                sys.name(),
                x.len(),
                sys.state_frame().coordinates()[n - nc..].join(", ")
            );
        }
        full[n - nc..].copy_from_slice(&x);
    }
    Ok((full, u))
}

/// A nalgebra matrix as a numpy array.
fn matrix<'py>(py: Python<'py>, x: &nalgebra::DMatrix<f64>) -> Matrix<'py> {
    Array2::from_shape_fn((x.nrows(), x.ncols()), |(i, j)| x[(i, j)]).into_pyarray(py)
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_function(wrap_pyfunction!(lqr, m)?)?;
    m.add("DrakeError", m.py().get_type::<DrakeError>())?;
    Ok(())
}
