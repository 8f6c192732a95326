//! The model file of a runtime FMU (`resources/drake-model.json`) and the model kinds it
//! names. The user's files for `drake export --linear` and `--polynomial` are these same
//! structures in JSON or TOML.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The model file's name inside the FMU's `resources/` folder.
pub const MODEL_FILE: &str = "drake-model.json";

/// The version of the model file format this runtime reads and writes.
pub const FORMAT: u32 = 1;

/// The model file of a runtime FMU: which kind of model and where its data is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// The format version ([`FORMAT`]).
    pub format: u32,
    /// The model.
    pub model: Model,
    /// The default experiment, where it differs from the runtime's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<Experiment>,
}

/// A default experiment (each field optional: the runtime's default otherwise).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Start time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_time: Option<f64>,
    /// Stop time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    /// Communication step (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<f64>,
    /// Relative tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

/// The kinds of model the runtime builds from data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Model {
    /// A built-in example of `fmu/models/models.txt`, by name.
    Example {
        /// The example's name.
        name: String,
    },
    /// A rigid-body plant from a URDF file.
    Urdf(UrdfModel),
    /// A linear or affine system.
    Linear(LinearModel),
    /// A polynomial system.
    Polynomial(PolynomialModel),
    /// A time-varying state-feedback controller `u = u0(t) - K(t) (x - x0(t))` (TVLQR).
    StateFeedback(StateFeedbackModel),
    /// An SSP composition run by the bundled master (the composite runtime's kind).
    Composite(CompositeModel),
}

impl Model {
    /// The kind's name as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            Model::Example { .. } => "example",
            Model::Urdf(_) => "urdf",
            Model::Linear(_) => "linear",
            Model::Polynomial(_) => "polynomial",
            Model::StateFeedback(_) => "state_feedback",
            Model::Composite(_) => "composite",
        }
    }
}

/// A rigid-body plant from URDF: `x = [q; v]`, inputs the actuators' efforts (the URDF's
/// transmissions, or the joints listed in `inputs`), outputs the state (or the coordinates
/// listed in `outputs`). Effort limits become input limits (saturation with located switching
/// times); joint damping is the dynamics' viscous friction (and a tunable parameter).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfModel {
    /// The URDF file, relative to the resources folder.
    pub urdf: String,
    /// The model name (default: the robot's name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The actuated joints, in input order (default: the URDF's transmissions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// The output coordinates (`<joint>` or `<joint>_dot`; default: the whole state).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// The default initial state `[q; v]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
}

/// A matrix as rows.
pub type Rows = Vec<Vec<f64>>;

/// A linear system `xdot = A x + B u (+ f0)`, `y = C x + D u (+ y0)`, or with a sample time
/// the discrete `x[n+1] = A x[n] + B u[n] (+ f0)`. Absent `B`: no inputs; absent `C`: the
/// identity (`y = x`); absent `D`: zeros. With `f0` or `y0` it is an affine system.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearModel {
    /// The model name (default: the file's stem).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One-line description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// `A` (`n x n`), as rows.
    #[serde(rename = "A")]
    pub a: Rows,
    /// `B` (`n x m`).
    #[serde(rename = "B", default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Rows>,
    /// `C` (`p x n`).
    #[serde(rename = "C", default, skip_serializing_if = "Option::is_none")]
    pub c: Option<Rows>,
    /// `D` (`p x m`).
    #[serde(rename = "D", default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Rows>,
    /// State offset `f0` (`n`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f0: Option<Vec<f64>>,
    /// Output offset `y0` (`p`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y0: Option<Vec<f64>>,
    /// Sample period (s) of a discrete-time system.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_time: Option<f64>,
    /// Initial state (`n`; default zeros).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
    /// Input names (`m`; default `u[i]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// State names (`n`; default `x[i]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub states: Option<Vec<String>>,
    /// Output names (`p`; default `y[i]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
}

/// A polynomial system `xdot = f(x, u, t)`, `y = g(x, u, t)` (or with a sample time the
/// discrete `x[n+1] = f(x, u, t)`), each component a polynomial written in the state and
/// input names, `t` and the named constants (`v`, `-x + mu*(1 - x^2)*v + u`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolynomialModel {
    /// The model name (default: the file's stem).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One-line description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// State names (`n`).
    pub states: Vec<String>,
    /// Input names (`m`; default none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<String>,
    /// Output names (`p`; default: the state names when `g` is absent, else `y[i]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// The dynamics (or the update), one polynomial per state.
    pub f: Vec<String>,
    /// The outputs (default `y = x`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g: Option<Vec<String>>,
    /// Named constants the polynomials may use.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub constants: BTreeMap<String, f64>,
    /// Sample period (s) of a discrete-time system.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_time: Option<f64>,
    /// Initial state (`n`; default zeros).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
}

/// A piecewise-polynomial trajectory as data: drake-core's `Trajectory` exactly (its pieces,
/// coefficients and segments), so that the runtime evaluates it bit for bit as the process
/// that wrote it. On piece `k` (`t0[k] <= t <= t1[k]`) element `i` is
/// `sum_p coefficients[k][i][p] theta^p` with `theta = (t - t0[k]) / (t1[k] - t0[k])`; the
/// value is left-continuous at a segment start and held at the end values outside
/// `[t0[0], t1[last]]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryModel {
    /// The start time of each piece (non-decreasing).
    pub t0: Vec<f64>,
    /// The end time of each piece (`t0[k] <= t1[k] <= t0[k + 1]`).
    pub t1: Vec<f64>,
    /// Per piece, per element: the coefficients of `theta^0, theta^1, ...` (1 to 8 of them;
    /// the powers left out are 0).
    pub coefficients: Vec<Vec<Vec<f64>>>,
    /// The first piece of each segment (where the value may jump); default `[0]`, one
    /// segment.
    #[serde(default = "one_segment", skip_serializing_if = "is_one_segment")]
    pub segment_starts: Vec<usize>,
}

fn one_segment() -> Vec<usize> {
    vec![0]
}

fn is_one_segment(s: &[usize]) -> bool {
    s == [0]
}

/// Limits `min <= u <= max` on each output (finite).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsModel {
    /// The lower limits (one per output).
    pub min: Vec<f64>,
    /// The upper limits (one per output).
    pub max: Vec<f64>,
}

/// A time-varying state-feedback controller `u = u0(t) - K(t) (x - x0(t))` (drake-core's
/// `StateFeedback::time_varying`, e.g. TVLQR along a planned trajectory): inputs the plant's
/// state `x` (`n`), outputs the plant's input `u` (`m`), no states (a direct feedthrough),
/// unless `input_limits` clamp the output (then through core's `Saturated`: one mode per
/// output as a discrete state, the switches located as zero crossings). Outside the span of
/// the trajectories their end values are held (so after the plan's end the controller is the
/// constant law at its final `K`, `x0`, `u0`; a constant law, e.g. `drake lqr --input-limits`,
/// is one constant piece). With `sample_time` the law is sampled with that period (offset 0)
/// and held in between (a discrete LQR), as core's `StateFeedback::sampled`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateFeedbackModel {
    /// The model name (default: the file's stem).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One-line description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Input names (`n`: the plant's states, as its outputs name them).
    pub inputs: Vec<String>,
    /// Output names (`m`: the plant's inputs).
    pub outputs: Vec<String>,
    /// `K(t)` (`m x n`) column-major: `m n` elements, element `j m + i` is `K[i][j]`.
    #[serde(rename = "K")]
    pub k: TrajectoryModel,
    /// The nominal state `x0(t)` (`n` elements).
    pub x0: TrajectoryModel,
    /// The nominal input `u0(t)` (`m` elements).
    pub u0: TrajectoryModel,
    /// Output limits, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_limits: Option<LimitsModel>,
    /// The sample period (s) of a sampled law; absent: continuous.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_time: Option<f64>,
}

/// An SSP composition as one FMU: the bundled master runs the components over communication
/// steps of `step_size` (see `drake_fmu::master::CoSimulationSystem`), or, with
/// `model_exchange`, the components' Model Exchange interfaces form one continuous system
/// (`drake_fmu::ssp::Ssp::model_exchange_diagram`) that the FMU's master integrates.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompositeModel {
    /// The system structure description, relative to the resources folder (its components'
    /// FMUs are relative to it, as in the SSP).
    pub ssd: String,
    /// The model name (default: the SSP's system name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The master's communication step (s).
    pub step_size: f64,
    /// Stepping order: `gauss-seidel` (default) or `jacobi`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<String>,
    /// Loop solver: `none` (default), `fixed-point` or `newton`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loop_solver: Option<String>,
    /// Step-size control tolerance (none: fixed steps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_tolerance: Option<f64>,
    /// Run the components for Model Exchange in one continuous system (a plain
    /// interconnection of Model Exchange FMUs) instead of co-simulating them.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub model_exchange: bool,
}

impl ModelFile {
    /// A model file of the current format.
    pub fn new(model: Model) -> Self {
        ModelFile {
            format: FORMAT,
            model,
            experiment: None,
        }
    }

    /// The path of the model file in `resources`.
    pub fn path(resources: &Path) -> PathBuf {
        resources.join(MODEL_FILE)
    }

    /// Reads the model file of the resources folder `resources`.
    pub fn read(resources: &Path) -> Result<ModelFile> {
        let path = Self::path(resources);
        let src = crate::source::read::<ModelFile>(&path)?;
        if src.value.format != FORMAT {
            return Err(Error::element(
                &path,
                src.line_of("format"),
                "format",
                format!(
                    "format {} is not the one this runtime reads ({FORMAT}): export the FMU again with this drake",
                    src.value.format
                ),
            ));
        }
        Ok(src.value)
    }

    /// Writes the model file into `resources` (created if needed).
    pub fn write(&self, resources: &Path) -> Result<PathBuf> {
        std::fs::create_dir_all(resources)
            .map_err(|e| Error::file(resources, format!("cannot create: {e}")))?;
        let path = Self::path(resources);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::file(&path, format!("cannot serialize: {e}")))?;
        std::fs::write(&path, text)
            .map_err(|e| Error::file(&path, format!("cannot write: {e}")))?;
        Ok(path)
    }
}
