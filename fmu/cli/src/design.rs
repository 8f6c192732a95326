//! `drake lqr`, `drake kalman`, `drake identify` and `drake trajopt`: feedback and estimator
//! design, subspace identification and trajectory optimization on an FMU or example, JSON
//! on stdout, and with `--export FILE.fmu` the designed controller or estimator written as an
//! FMU of the prebuilt runtime's linear/affine kind, or the TVLQR controller of a plan as its
//! state_feedback kind (no compiler).
//!
//! - The LQR controller `u = u0 - K (x - x0)` is static and affine: the model file's `D = -K`,
//!   `y0 = u0 + K x0`, inputs named after the plant's states, outputs after its inputs. A
//!   discrete design (`--discrete h`) holds its value between the hits (zero-order hold):
//!   `m` discrete states `z[k+1] = -K x[k] + u0 + K x0`, output `z`.
//! - The steady-state Kalman estimator of the linearization at `(x0, u0)` (output
//!   `y0 = g(x0, u0)`) in the plant's own coordinates:
//!   `x̂' = A (x̂ - x0) + B (u - u0) + f(x0, u0) + L (y - y0 - C (x̂ - x0) - D (u - u0))`,
//!   an affine system with inputs `[u; y]` and output `x̂` (discrete with `--discrete h`: the
//!   predictor `x̂[k+1]` of the zero-order-hold discretization).
//! - The identified model (`drake identify`, PO-MOESP on a CSV in fmpy's layout) is the
//!   discrete linear model itself, with its initial state and the data's names.
//! - The TVLQR controller along a plan (`drake trajopt --export`) is the runtime's
//!   state_feedback kind: `K(t)`, `x0(t)`, `u0(t)` written as the core's trajectories exactly
//!   (the FMU evaluates the law bit for bit as core's `StateFeedback`), holding the final
//!   law after the plan's end.
//! - With `drake lqr --input-limits LO,HI` the LQR controller is the state_feedback kind too
//!   (`K`, `x0`, `u0` one constant piece each, the output clamped, the switches located as
//!   zero crossings; sampled with `--discrete h`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Args;
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};

use drake_core::controllers::{lqr_at, tvlqr, Lqr, LqrOptions};
use drake_core::estimators::{kalman_continuous, kalman_discrete, KalmanGain};
use drake_core::identification::{subspace, IoData};
use drake_core::planning::{direct_collocation, PlannedTrajectory, TrajectoryProblem};
use drake_core::primitives::lti::linearize_with_tolerance;
use drake_core::InputLimits;
use drake_core::System;
use drake_fmu_runtime::{
    At, LimitsModel, LinearModel, Model, ModelFile, StateFeedbackModel, TrajectoryModel,
};

use crate::analyze::{print, ModelArgs};
use crate::runtime::{self, Check};
use crate::target::{parse_assignments, Continuous, Target};

/// Arguments of `drake lqr`.
#[derive(Args, Debug)]
pub struct LqrArgs {
    /// The model, parameters, input (the operating input `u0`), time.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The operating point NAME=VALUE (states; the others keep the model's initial state).
    #[arg(long, value_name = "NAME=VALUE")]
    pub at: Vec<String>,
    /// The state weight `Q`: its diagonal `q1,q2,...`, or a CSV file of the full matrix.
    #[arg(long, value_name = "DIAG|FILE.csv", allow_hyphen_values = true)]
    pub q: String,
    /// The input weight `R`: its diagonal `r1,...`, or a CSV file of the full matrix.
    #[arg(long, value_name = "DIAG|FILE.csv", allow_hyphen_values = true)]
    pub r: String,
    /// Design a discrete controller with this sample period (a continuous plant is
    /// discretized by zero-order hold).
    #[arg(long, value_name = "H")]
    pub discrete: Option<f64>,
    /// The largest `|f(x0, u0)|` accepted as an equilibrium.
    #[arg(long = "equilibrium-tolerance", default_value_t = 1e-6)]
    pub equilibrium_tolerance: f64,
    /// Write the controller as an FMU (FMI 2.0, the prebuilt runtime: no compiler).
    #[arg(long, value_name = "FILE.fmu")]
    pub export: Option<PathBuf>,
    /// Clamp the exported controller's outputs to `lo,hi` (every input of the plant), e.g.
    /// an actuator's torque limit; the switches are located as zero crossings.
    #[arg(
        long = "input-limits",
        value_name = "LO,HI",
        allow_hyphen_values = true
    )]
    pub input_limits: Option<String>,
}

/// Arguments of `drake kalman`.
#[derive(Args, Debug)]
pub struct KalmanArgs {
    /// The model, parameters, input (the operating input `u0`), time.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The operating point NAME=VALUE (states; the others keep the model's initial state).
    #[arg(long, value_name = "NAME=VALUE")]
    pub at: Vec<String>,
    /// The process noise `W` (intensity; per step with --discrete): its diagonal or a CSV
    /// file.
    #[arg(long, value_name = "DIAG|FILE.csv", allow_hyphen_values = true)]
    pub w: String,
    /// The measurement noise covariance `V`: its diagonal or a CSV file.
    #[arg(long, value_name = "DIAG|FILE.csv", allow_hyphen_values = true)]
    pub v: String,
    /// Design the discrete (predictor) estimator of the zero-order-hold discretization with
    /// this period.
    #[arg(long, value_name = "H")]
    pub discrete: Option<f64>,
    /// The largest `|f(x0, u0)|` accepted as an equilibrium.
    #[arg(long = "equilibrium-tolerance", default_value_t = 1e-6)]
    pub equilibrium_tolerance: f64,
    /// Write the estimator as an FMU (FMI 2.0, the prebuilt runtime: no compiler).
    #[arg(long, value_name = "FILE.fmu")]
    pub export: Option<PathBuf>,
}

/// Arguments of `drake identify`.
#[derive(Args, Debug)]
pub struct IdentifyArgs {
    /// The data: a CSV in fmpy's layout (a `time` column, uniformly sampled, then signals).
    pub data: PathBuf,
    /// The input columns, `a,b,...`.
    #[arg(long, value_delimiter = ',', required = true)]
    pub inputs: Vec<String>,
    /// The output columns, `y1,y2,...`.
    #[arg(long, value_delimiter = ',', required = true)]
    pub outputs: Vec<String>,
    /// The model order (number of states).
    #[arg(long)]
    pub order: usize,
    /// Block rows of the past and future horizon (default `max(order + 1, 10)`).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Write the identified model as an FMU (FMI 2.0, the prebuilt runtime: no compiler).
    #[arg(long, value_name = "FILE.fmu")]
    pub export: Option<PathBuf>,
}

/// Arguments of `drake trajopt`.
#[derive(Args, Debug)]
pub struct TrajoptArgs {
    /// The model, parameters, time.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The initial state NAME=VALUE (the others: the model's initial state).
    #[arg(long, value_name = "NAME=VALUE")]
    pub from: Vec<String>,
    /// The final state NAME=VALUE (the others: the model's initial state).
    #[arg(long, value_name = "NAME=VALUE", required = true)]
    pub to: Vec<String>,
    /// The duration (s).
    #[arg(long)]
    pub duration: f64,
    /// Number of knots of the Hermite-Simpson collocation.
    #[arg(long, default_value_t = 21)]
    pub knots: usize,
    /// Limits `lo,hi` on every input (default: the model's own, if any).
    #[arg(
        long = "input-limits",
        value_name = "LO,HI",
        allow_hyphen_values = true
    )]
    pub input_limits: Option<String>,
    /// Bounds NAME=LO:HI on a state at every knot (repeatable; `inf` for none on a side),
    /// e.g. a cart's track.
    #[arg(
        long = "state-bounds",
        value_name = "NAME=LO:HI",
        allow_hyphen_values = true
    )]
    pub state_bounds: Vec<String>,
    /// The input at the final knot NAME=VALUE, imposed (the others: the model's start
    /// values); e.g. the input that holds the final state, so that the controller held after
    /// the plan's end keeps it. Default: free.
    #[arg(long = "final-input", value_name = "NAME=VALUE")]
    pub final_input: Vec<String>,
    /// The input weight `R`: its diagonal or a CSV file (default: the identity); of the
    /// plan's cost and of the TVLQR cost.
    #[arg(long, value_name = "DIAG|FILE.csv")]
    pub r: Option<String>,
    /// Where to write the plan at the knots (CSV in fmpy's layout: time, states, inputs).
    #[arg(long, value_name = "FILE.csv")]
    pub output: PathBuf,
    /// Write the TVLQR controller that stabilizes the plan, `u = u0(t) - K(t) (x - x0(t))`,
    /// as an FMU (FMI 2.0, the prebuilt runtime's state_feedback kind: no compiler). Its
    /// inputs are the plant's states (named as the plant's outputs when there are as many),
    /// its outputs the plant's inputs; after the plan's end it holds the final law. The
    /// Riccati ODE is integrated backwards at rtol = atol = 1e-8.
    #[arg(long, value_name = "FILE.fmu")]
    pub export: Option<PathBuf>,
    /// The TVLQR state weight `Q`: its diagonal or a CSV file (default: the identity).
    #[arg(long, value_name = "DIAG|FILE.csv")]
    pub q: Option<String>,
    /// The TVLQR final cost `Qf`: its diagonal or a CSV file (default: the cost-to-go `S`
    /// of the infinite-horizon LQR with `Q`, `R` of the linearization at the plan's final
    /// state and input, so that the final gain is that LQR's).
    #[arg(long, value_name = "DIAG|FILE.csv")]
    pub qf: Option<String>,
    /// Clamp the exported controller's outputs to the plan's input limits (default: the
    /// unlimited law).
    #[arg(long)]
    pub saturate: bool,
}

/// A weight or covariance: a diagonal `a,b,...` or a CSV file of the full `n x n` matrix.
fn weight(flag: &str, value: &str, n: usize) -> anyhow::Result<DMatrix<f64>> {
    let path = Path::new(value);
    let rows: Vec<Vec<f64>> = if path.is_file() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("{flag}: reading {value}"))?;
        let rows = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(k, l)| numbers(l).with_context(|| format!("{flag}: {value} line {}", k + 1)))
            .collect::<anyhow::Result<Vec<_>>>()?;
        if rows.len() != n || rows.iter().any(|r| r.len() != n) {
            bail!("{flag}: {value} must hold a {n} x {n} matrix (one row per line)");
        }
        rows
    } else {
        let d = numbers(value).with_context(|| format!("{flag} {value}"))?;
        if d.len() != n {
            bail!(
                "{flag} {value}: {} diagonal entries, the model needs {n}",
                d.len()
            );
        }
        (0..n)
            .map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect())
            .collect()
    };
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

/// `--state-bounds NAME=LO:HI ...` over the designed `states` (unbounded where not named).
fn state_bounds(given: &[String], states: &[String]) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    let n = states.len();
    let (mut lo, mut hi) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    for g in given {
        let bad = || format!("--state-bounds {g}: expected NAME=LO:HI (numbers, or inf)");
        let (name, range) = g.split_once('=').with_context(bad)?;
        let (a, b) = range.split_once(':').with_context(bad)?;
        let num = |v: &str| v.trim().parse::<f64>().ok().filter(|x| !x.is_nan());
        let (a, b) = (num(a).with_context(bad)?, num(b).with_context(bad)?);
        if a > b {
            bail!("--state-bounds {g}: LO > HI");
        }
        let i = states
            .iter()
            .position(|s| s == name.trim())
            .with_context(|| {
                format!(
                    "--state-bounds {g}: no state '{}' (states: {})",
                    name.trim(),
                    states.join(", ")
                )
            })?;
        (lo[i], hi[i]) = (a, b);
    }
    Ok((lo, hi))
}

/// `--input-limits LO,HI` as limits on each of `m` inputs.
fn input_limits(text: &str, m: usize) -> anyhow::Result<InputLimits> {
    let v = numbers(text).with_context(|| format!("--input-limits {text}"))?;
    if v.len() != 2 || v[0] > v[1] {
        bail!("--input-limits {text}: expected LO,HI with LO <= HI");
    }
    Ok(InputLimits {
        min: vec![v[0]; m],
        max: vec![v[1]; m],
    })
}

fn numbers(s: &str) -> anyhow::Result<Vec<f64>> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| format!("'{}' is not a finite number", v.trim()))
        })
        .collect()
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn eigen_pairs(e: &[nalgebra::Complex<f64>]) -> Value {
    json!(e.iter().map(|c| [c.re, c.im]).collect::<Vec<_>>())
}

/// The operating point: the resolved model, its full state `x` and input `u`.
fn point(model: &ModelArgs, at: &[String]) -> anyhow::Result<(Target, Vec<f64>, Vec<f64>)> {
    let (target, u, _t) = model.resolve()?;
    let x = target.state_vector("--at", &parse_assignments("--at", at)?)?;
    Ok((target, x, u))
}

/// What a design works on: the system itself, or, for a system with continuous and discrete
/// states (an FMU imported for Model Exchange keeps its time-event bookkeeping as discrete
/// states), its continuous part with the discrete states held; the designed states' values
/// and names.
struct Designed<'a> {
    system: &'a dyn System,
    x: Vec<f64>,
    states: Vec<String>,
}

fn designed<'a>(target: &'a Target, cont: &'a Option<Continuous<'a>>, x: &[f64]) -> Designed<'a> {
    let nd = target.system.num_discrete_states();
    match cont {
        Some(c) => Designed {
            system: c,
            x: x[nd..].to_vec(),
            states: target.continuous_states().to_vec(),
        },
        None => Designed {
            system: target.system.as_ref(),
            x: x.to_vec(),
            states: target.states.clone(),
        },
    }
}

fn continuous_part<'a>(target: &'a Target, x: &[f64]) -> Option<Continuous<'a>> {
    let sys = target.system.as_ref();
    (sys.num_discrete_states() > 0 && sys.num_continuous_states() > 0).then(|| target.continuous(x))
}

/// The name of the exported model: the stem of `path`, which must end in `.fmu`.
fn export_stem(path: &Path) -> anyhow::Result<String> {
    if path.extension().and_then(|e| e.to_str()) != Some("fmu") {
        bail!(
            "--export {}: the file name must end in .fmu",
            path.display()
        );
    }
    Ok(path
        .file_stem()
        .and_then(|s| s.to_str())
        .context("--export: the file has no name")?
        .to_string())
}

/// Writes `model` (named after the file's stem) as the FMU `path` through the runtime.
fn export_linear(mut model: LinearModel, path: &Path) -> anyhow::Result<()> {
    model.name = Some(export_stem(path)?);
    export_model(Model::Linear(model), path)
}

/// Writes `model` as the FMU `path` (FMI 2.0) through the runtime.
fn export_model(model: Model, path: &Path) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let check = Check {
        at: At::new(path, None),
        data_dir: dir.clone(),
    };
    let written = runtime::export(
        &ModelFile::new(model),
        &[],
        &[(2, dir)],
        crate::package3::Form3::default(),
        &check,
    )
    .with_context(|| format!("exporting {}", path.display()))?;
    for w in written {
        if w != path {
            std::fs::rename(&w, path)
                .with_context(|| format!("moving {} to {}", w.display(), path.display()))?;
        }
    }
    Ok(())
}

/// The model file of the LQR controller (see the module docs). Its inputs are named after the
/// plant's outputs when there are as many as designed states (the state read through the
/// outputs, as `drake compose feedback` connects them), else after the states.
fn controller_model(d: &Lqr, target: &Target, states: &[String]) -> LinearModel {
    let k = &d.k;
    let offset = DVector::from_column_slice(&d.u0) + k * DVector::from_column_slice(&d.x0);
    let m = k.nrows();
    let mut model = LinearModel {
        description: Some(format!(
            "LQR controller u = u0 - K (x - x0) of {}",
            target.label
        )),
        inputs: Some(if target.outputs.len() == states.len() {
            target.outputs.clone()
        } else {
            states.to_vec()
        }),
        outputs: Some(target.inputs.clone()),
        ..Default::default()
    };
    match d.period {
        None => {
            model.a = Vec::new();
            model.d = Some(rows(&(-k)));
            model.y0 = Some(offset.iter().copied().collect());
        }
        Some(h) => {
            model.a = rows(&DMatrix::zeros(m, m));
            model.b = Some(rows(&(-k)));
            model.f0 = Some(offset.iter().copied().collect());
            model.sample_time = Some(h);
            model.x0 = Some(d.u0.clone());
            model.states = Some(target.inputs.iter().map(|u| format!("{u}_held")).collect());
        }
    }
    model
}

/// The LQR controller with output limits (see the module docs) as the runtime's
/// state_feedback kind: `K`, `x0`, `u0` each one constant piece, sampled with the design's
/// period.
fn limited_controller_model(
    d: &Lqr,
    target: &Target,
    states: &[String],
    limits: InputLimits,
    name: String,
) -> StateFeedbackModel {
    let constant = |v: &[f64], frame: &str| {
        let mut t = drake_core::Trajectory::new(drake_core::Frame::indexed(frame, frame, v.len()));
        t.push_constant(0.0, 1.0, v);
        TrajectoryModel::from_trajectory(&t)
    };
    StateFeedbackModel {
        description: Some(format!(
            "LQR controller u = u0 - K (x - x0) of {}, clamped to [{:?}, {:?}]{} (a constant law: \
             one constant piece, held)",
            target.label,
            limits.min,
            limits.max,
            d.period
                .map_or(String::new(), |h| format!(", sampled every {h} s"))
        )),
        name: Some(name),
        inputs: if target.outputs.len() == states.len() {
            target.outputs.clone()
        } else {
            states.to_vec()
        },
        outputs: target.inputs.clone(),
        k: constant(d.k.as_slice(), "K"),
        x0: constant(&d.x0, "x0"),
        u0: constant(&d.u0, "u0"),
        input_limits: Some(LimitsModel {
            min: limits.min,
            max: limits.max,
        }),
        sample_time: d.period,
    }
}

/// `drake lqr`.
pub fn lqr_cmd(args: &LqrArgs) -> anyhow::Result<()> {
    let limits = match (&args.input_limits, &args.export) {
        (Some(_), None) => {
            bail!("--input-limits shapes the exported controller: give --export FILE.fmu")
        }
        (Some(l), Some(path)) => {
            export_stem(path)?;
            Some(l)
        }
        (None, _) => None,
    };
    let (target, x, u) = point(&args.model, &args.at)?;
    let limits = limits.map(|l| input_limits(l, u.len())).transpose()?;
    let cont = continuous_part(&target, &x);
    let des = designed(&target, &cont, &x);
    let q = weight("--q", &args.q, des.x.len())?;
    let r = weight("--r", &args.r, u.len())?;
    let opts = LqrOptions {
        discrete_period: args.discrete,
        equilibrium_tolerance: args.equilibrium_tolerance,
        ..Default::default()
    };
    let d = lqr_at(des.system, &des.x, Some(&u), &q, &r, &opts)
        .with_context(|| format!("LQR design for {}", target.label))?;
    match (&args.export, limits.clone()) {
        (Some(path), Some(l)) => {
            let m = limited_controller_model(&d, &target, &des.states, l, export_stem(path)?);
            export_model(Model::StateFeedback(m), path)?;
        }
        (Some(path), None) => export_linear(controller_model(&d, &target, &des.states), path)?,
        (None, _) => {}
    }
    print(&json!({
        "K": rows(&d.k),
        "S": rows(&d.s),
        "closed_loop_eigenvalues": eigen_pairs(&d.closed_loop_eigenvalues),
        "x0": d.x0,
        "u0": d.u0,
        "period": d.period,
        "residual": d.residual,
        "states": des.states,
        "inputs": target.inputs,
        "export": args.export,
        "input_limits": limits.map(|l| json!({"min": l.min, "max": l.max})),
    }))
}

/// `drake kalman`.
pub fn kalman_cmd(args: &KalmanArgs) -> anyhow::Result<()> {
    let (target, x_full, u) = point(&args.model, &args.at)?;
    let cont = continuous_part(&target, &x_full);
    let des = designed(&target, &cont, &x_full);
    let (sys, x) = (des.system, des.x.clone());
    let n = x.len();
    let p = sys.num_outputs();
    let w = weight("--w", &args.w, n)?;
    let v = weight("--v", &args.v, p)?;
    let lin = linearize_with_tolerance(sys, target.t0, &x, &u, args.equilibrium_tolerance)
        .with_context(|| format!("linearizing {}", target.label))?;
    let lin = match (args.discrete, lin.is_discrete()) {
        (Some(h), false) => lin.discretize(h)?,
        _ => lin,
    };
    let (a, b, c, dd) = (lin.a(), lin.b(), lin.c(), lin.d());
    let g: KalmanGain = if lin.is_discrete() {
        kalman_discrete(a, None, c, &w, &v)
    } else {
        kalman_continuous(a, None, c, &w, &v, None)
    }
    .with_context(|| format!("Kalman design for {}", target.label))?;
    if let Some(path) = &args.export {
        let mut y0 = vec![0.0; p];
        sys.output(target.t0, &x, &u, &mut y0)
            .with_context(|| format!("the output of {} at the point", target.label))?;
        let (xv, uv, yv) = (
            DVector::from_column_slice(&x),
            DVector::from_column_slice(&u),
            DVector::from_column_slice(&y0),
        );
        let l = &g.l;
        let ao = a - l * c;
        let bu = b - l * dd;
        let m = u.len();
        let mut bo = DMatrix::zeros(n, m + p);
        bo.view_mut((0, 0), (n, m)).copy_from(&bu);
        bo.view_mut((0, m), (n, p)).copy_from(l);
        // The linearization's f(x0, u0) is 0 (continuous) or x0 (discrete) at an equilibrium.
        let f = if lin.is_discrete() {
            xv.clone()
        } else {
            DVector::zeros(n)
        };
        let f0 = f - &ao * &xv - &bu * &uv - l * &yv;
        let mut inputs = target.inputs.clone();
        inputs.extend(target.outputs.iter().cloned());
        let model = LinearModel {
            description: Some(format!(
                "steady-state Kalman estimator of {} (inputs [u; y], output the state estimate)",
                target.label
            )),
            a: rows(&ao),
            b: Some(rows(&bo)),
            f0: Some(f0.iter().copied().collect()),
            sample_time: lin.is_discrete().then(|| lin.period()),
            x0: Some(x.clone()),
            inputs: Some(inputs),
            states: Some(des.states.iter().map(|s| format!("{s}_est")).collect()),
            outputs: Some(des.states.iter().map(|s| format!("{s}_hat")).collect()),
            ..Default::default()
        };
        export_linear(model, path)?;
    }
    print(&json!({
        "L": rows(&g.l),
        "P": rows(&g.p),
        "M": g.m.as_ref().map(rows),
        "observer_eigenvalues": eigen_pairs(&g.observer_eigenvalues),
        "x0": x,
        "u0": u,
        "period": lin.is_discrete().then(|| lin.period()),
        "states": des.states,
        "outputs": target.outputs,
        "export": args.export,
    }))
}

/// `drake identify`.
pub fn identify_cmd(args: &IdentifyArgs) -> anyhow::Result<()> {
    let ins: Vec<&str> = args.inputs.iter().map(String::as_str).collect();
    let outs: Vec<&str> = args.outputs.iter().map(String::as_str).collect();
    let data = IoData::read_csv(&args.data, &ins, &outs)
        .with_context(|| format!("reading {}", args.data.display()))?;
    let id = subspace(&data, args.order, args.horizon).with_context(|| {
        format!(
            "identifying a model of order {} from {}",
            args.order,
            args.data.display()
        )
    })?;
    let sys = &id.system;
    let period = sys.sample_time().map(|s| s.period);
    let states: Vec<String> = (0..args.order).map(|i| format!("x{}", i + 1)).collect();
    if let Some(path) = &args.export {
        let model = LinearModel {
            description: Some(format!(
                "order-{} model identified (PO-MOESP) from {}",
                args.order,
                args.data.display()
            )),
            a: rows(sys.a()),
            b: Some(rows(sys.b())),
            c: Some(rows(sys.c())),
            d: Some(rows(sys.d())),
            sample_time: period,
            x0: Some(id.x0.clone()),
            inputs: Some(args.inputs.clone()),
            states: Some(states.clone()),
            outputs: Some(args.outputs.clone()),
            ..Default::default()
        };
        export_linear(model, path)?;
    }
    print(&json!({
        "A": rows(sys.a()),
        "B": rows(sys.b()),
        "C": rows(sys.c()),
        "D": rows(sys.d()),
        "x0": id.x0,
        "period": period,
        "singular_values": id.singular_values,
        "horizon": id.horizon,
        "fit": {"nrmse": id.fit.nrmse, "vaf": id.fit.vaf, "rms_error": id.fit.rms_error},
        "inputs": args.inputs,
        "outputs": args.outputs,
        "export": args.export,
    }))
}

/// `drake trajopt`.
pub fn trajopt_cmd(args: &TrajoptArgs) -> anyhow::Result<()> {
    match &args.export {
        Some(path) => {
            export_stem(path)?;
        }
        None if args.q.is_some() || args.qf.is_some() || args.saturate => {
            bail!("--q, --qf and --saturate shape the exported controller: give --export FILE.fmu")
        }
        None => {}
    }
    let (target, _u, _t) = args.model.resolve()?;
    let from = target.state_vector("--from", &parse_assignments("--from", &args.from)?)?;
    let to = target.state_vector("--to", &parse_assignments("--to", &args.to)?)?;
    let cont = continuous_part(&target, &from);
    let des = designed(&target, &cont, &from);
    let nd = from.len() - des.x.len();
    let m = des.system.num_inputs();
    let mut prob = TrajectoryProblem::new(
        des.x.clone(),
        to[nd..].to_vec(),
        args.duration,
        args.knots,
        m,
    );
    if let Some(l) = &args.input_limits {
        prob.input_limits = Some(input_limits(l, m)?);
    }
    if let Some(r) = &args.r {
        prob.r = weight("--r", r, m)?;
    }
    if !args.state_bounds.is_empty() {
        prob.state_bounds = Some(state_bounds(&args.state_bounds, &des.states)?);
    }
    if !args.final_input.is_empty() {
        prob.u_to = Some(target.input_vector(
            "--final-input",
            &parse_assignments("--final-input", &args.final_input)?,
        )?);
    }
    let plan = direct_collocation(des.system, &prob)
        .with_context(|| format!("trajectory optimization for {}", target.label))?;
    let mut csv = String::from("\"time\"");
    for name in des.states.iter().chain(&target.inputs) {
        csv.push_str(&format!(",\"{name}\""));
    }
    csv.push('\n');
    for ((t, x), u) in plan.times.iter().zip(&plan.states).zip(&plan.inputs) {
        csv.push_str(&t.to_string());
        for v in x.iter().chain(u) {
            csv.push_str(&format!(",{v}"));
        }
        csv.push('\n');
    }
    std::fs::write(&args.output, csv)
        .with_context(|| format!("writing {}", args.output.display()))?;
    let feedback = match &args.export {
        Some(path) => Some(export_tvlqr(args, &target, &des, &prob, &plan, path)?),
        None => None,
    };
    print(&json!({
        "converged": plan.converged,
        "iterations": plan.iterations,
        "cost": plan.cost,
        "constraint_violation": plan.constraint_violation,
        "knots": plan.times.len(),
        "states": des.states,
        "inputs": target.inputs,
        "output": args.output,
        "export": args.export,
        "tvlqr": feedback,
    }))
}

/// The Riccati ODE's integration tolerance (relative and absolute) of `drake trajopt
/// --export`.
const TVLQR_TOLERANCE: f64 = 1e-8;

/// TVLQR along `plan` of `des` (see [`TrajoptArgs::export`]), written as the FMU `path`;
/// returns what the JSON reports of it.
fn export_tvlqr(
    args: &TrajoptArgs,
    target: &Target,
    des: &Designed,
    prob: &TrajectoryProblem,
    plan: &PlannedTrajectory,
    path: &Path,
) -> anyhow::Result<Value> {
    let name = export_stem(path)?;
    let n = des.x.len();
    let q = match &args.q {
        Some(q) => weight("--q", q, n)?,
        None => DMatrix::identity(n, n),
    };
    let r = &prob.r;
    let (xf, uf) = (
        plan.states.last().context("the plan has no knots")?,
        plan.inputs.last().context("the plan has no knots")?,
    );
    let qf = match &args.qf {
        Some(qf) => weight("--qf", qf, n)?,
        None => {
            let opts = LqrOptions {
                equilibrium_tolerance: f64::INFINITY,
                ..Default::default()
            };
            lqr_at(des.system, xf, Some(uf), &q, r, &opts)
                .with_context(|| {
                    format!(
                        "the default --qf, the LQR at the plan's end of {} (give --qf)",
                        target.label
                    )
                })?
                .s
        }
    };
    let d = tvlqr(
        des.system,
        &plan.state,
        &plan.input,
        &q,
        r,
        &qf,
        TVLQR_TOLERANCE,
    )
    .with_context(|| format!("TVLQR along the plan of {}", target.label))?;
    let limits = match (&prob.input_limits, args.saturate) {
        (_, false) => None,
        (Some(l), true) => Some(l.clone()),
        (None, true) => Some(
            des.system
                .input_limits()
                .context("--saturate: the plan has no input limits (give --input-limits)")?,
        ),
    };
    let model = StateFeedbackModel {
        name: Some(name),
        description: Some(format!(
            "TVLQR u = u0(t) - K(t) (x - x0(t)) along the plan of {} on [{}, {}] s (the final law held after it)",
            target.label, d.span.0, d.span.1
        )),
        inputs: if target.outputs.len() == des.states.len() {
            target.outputs.clone()
        } else {
            des.states.clone()
        },
        outputs: target.inputs.clone(),
        k: TrajectoryModel::from_trajectory(&d.k),
        x0: TrajectoryModel::from_trajectory(&d.x0),
        u0: TrajectoryModel::from_trajectory(&d.u0),
        input_limits: limits.map(|l| LimitsModel {
            min: l.min,
            max: l.max,
        }),
        sample_time: None,
    };
    export_model(Model::StateFeedback(model), path)?;
    Ok(json!({
        "Q": rows(&q),
        "R": rows(r),
        "Qf": rows(&qf),
        "K_start": rows(&d.k_at(d.span.0)),
        "K_end": rows(&d.k_at(d.span.1)),
        "gain_pieces": d.k.num_pieces(),
        "riccati_steps": d.steps,
        "tolerance": TVLQR_TOLERANCE,
        "saturated": args.saturate,
    }))
}
