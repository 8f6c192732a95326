//! # drake-sweep: parameter sweeps and Monte Carlo runs of one FMU or SSP
//!
//! A sweep runs one model (opened and unpacked once, [`Model`]) many times in the bundled
//! master, on a rayon pool of `jobs` threads. Each worker keeps its master and instance from
//! one run to the next: before a later run the FMU is reset ([`Model::reprepare`]:
//! `fmi2Reset` / `fmi3Reset`) and the run's start values go through the same initialization
//! as in a new instance ([`Model::prepare`]), so the results are bit for bit those of a new
//! instance (for an FMU that resets as the standard asks). A new instance is made instead
//! after a run that failed (its instance is dropped, never reused), when the reset fails, for
//! a Model Exchange FMU or an SSP (not reset in place), and for every run with
//! [`Spec::fresh_instances`] (`drake sweep --fresh-instances`). The runs are
//!
//! - the cartesian product of the **grid** variables ([`Grid`], `name=lo:hi:n`: `n` values
//!   from `lo` to `hi`, the last variable varying fastest),
//! - times `samples` **random draws** ([`Sample`], `name=uniform(a,b)`, `normal(mu,sigma)`,
//!   `lognormal(mu,sigma)`), and an optional per-run **model seed** (`seed_parameter`: a
//!   parameter such as LinearGaussian's `seed`, set to a fresh integer in `[0, 2^31)`).
//!
//! Run `r` is grid point `r / samples`, draw `r % samples`. Its random numbers come from
//! ChaCha8 seeded with the sweep's `seed` on stream `r` (draws in the order the variables
//! are given, the model seed last), so a run's values depend on `(seed, r)` only: the same
//! for any number of jobs, and for any split of the runs into batches (what the Python
//! package's Dask sweep ships to workers).
//!
//! Every variable is a start value: a parameter, a state's start value, or a seed. Each run is
//! reduced to one number per output ([`Reduce`]); a run that fails keeps its parameters, gets
//! `NaN` outputs and its error message, and the others go on. A setup error (an unknown
//! variable or output name, a malformed description) fails the whole sweep before any run.

#![forbid(unsafe_code)]

use std::fmt::Write as _;
use std::io::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution as _;
use rayon::prelude::*;

pub use drake_fmu::import::StartValue;
use drake_fmu::simulation::Prepared;
pub use drake_fmu::simulation::{Model, Settings};

/// Errors of a sweep's description or setup (a run's own failure is a [`RunResult::error`]).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A malformed variable, distribution, reduction or option.
    #[error("{what} '{text}': {message}")]
    Spec {
        /// Which option (`--grid`, `--sample`, `--reduce`, `--outputs`, ...).
        what: &'static str,
        /// The text given.
        text: String,
        /// What is wrong.
        message: String,
    },
    /// The model cannot be opened or set up (unknown variables, settings).
    #[error(transparent)]
    Model(#[from] drake_fmu::import::Error),
    /// The results cannot be written.
    #[error("{}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The thread pool cannot be built.
    #[error("cannot start {jobs} jobs: {message}")]
    Pool {
        /// The number of jobs asked.
        jobs: usize,
        /// Why.
        message: String,
    },
}

/// The result type of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A grid variable: `n` values evenly spaced from `lo` to `hi` (both included; `n = 1`
/// gives `lo`).
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The variable (a parameter or start value; SSP: `component.name`).
    pub name: String,
    /// The first value.
    pub lo: f64,
    /// The last value.
    pub hi: f64,
    /// The number of values (at least 1).
    pub n: usize,
}

impl Grid {
    /// Parses `name=lo:hi:n`.
    pub fn parse(text: &str) -> Result<Grid> {
        let bad = |message: &str| Error::Spec {
            what: "--grid",
            text: text.to_string(),
            message: message.to_string(),
        };
        let (name, range) = split_name(text).ok_or_else(|| bad("expected NAME=LO:HI:N"))?;
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad("expected NAME=LO:HI:N"));
        };
        let num = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(&format!("'{s}' is not a finite number")))
        };
        let n: usize = n
            .parse()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| bad(&format!("'{n}' is not a number of points (1 or more)")))?;
        Ok(Grid {
            name,
            lo: num(lo)?,
            hi: num(hi)?,
            n,
        })
    }

    /// Value `i` of `n`.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 {
            self.lo
        } else if i + 1 == self.n {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * i as f64 / (self.n - 1) as f64
        }
    }
}

/// A distribution to draw a variable from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// Uniform on `[a, b)`.
    Uniform {
        /// Lower bound.
        a: f64,
        /// Upper bound (`> a`).
        b: f64,
    },
    /// Normal with mean `mu` and standard deviation `sigma`.
    Normal {
        /// Mean.
        mu: f64,
        /// Standard deviation (`>= 0`).
        sigma: f64,
    },
    /// Log-normal: `exp(N(mu, sigma))`.
    LogNormal {
        /// Mean of the logarithm.
        mu: f64,
        /// Standard deviation of the logarithm (`>= 0`).
        sigma: f64,
    },
}

impl Distribution {
    fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        // Parameters are checked when parsed, so the constructors cannot fail here.
        match *self {
            Distribution::Uniform { a, b } => rand_distr::Uniform::new(a, b)
                .map(|d| d.sample(rng))
                .unwrap_or(a),
            Distribution::Normal { mu, sigma } => rand_distr::Normal::new(mu, sigma)
                .map(|d| d.sample(rng))
                .unwrap_or(mu),
            Distribution::LogNormal { mu, sigma } => rand_distr::LogNormal::new(mu, sigma)
                .map(|d| d.sample(rng))
                .unwrap_or(mu.exp()),
        }
    }
}

/// A random variable: `name=uniform(a,b)`, `name=normal(mu,sigma)`, `name=lognormal(mu,sigma)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The variable.
    pub name: String,
    /// Its distribution.
    pub distribution: Distribution,
}

impl Sample {
    /// Parses `name=dist(p1,p2)`.
    pub fn parse(text: &str) -> Result<Sample> {
        let bad = |message: String| Error::Spec {
            what: "--sample",
            text: text.to_string(),
            message,
        };
        let usage = "expected NAME=uniform(A,B), NAME=normal(MU,SIGMA) or NAME=lognormal(MU,SIGMA)";
        let (name, d) = split_name(text).ok_or_else(|| bad(usage.into()))?;
        let (kind, args) = d
            .strip_suffix(')')
            .and_then(|d| d.split_once('('))
            .ok_or_else(|| bad(usage.into()))?;
        let args: Vec<f64> = args
            .split(',')
            .map(|s| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(format!("'{}' is not a finite number", s.trim())))
            })
            .collect::<Result<_>>()?;
        let [p, q] = args[..] else {
            return Err(bad(format!(
                "{} takes two numbers, got {}",
                kind.trim(),
                args.len()
            )));
        };
        let distribution = match kind.trim() {
            "uniform" if q > p => Distribution::Uniform { a: p, b: q },
            "uniform" => return Err(bad(format!("uniform(a,b) needs a < b, got {p} >= {q}"))),
            "normal" | "lognormal" if q < 0.0 => {
                return Err(bad(format!("the standard deviation {q} is negative")))
            }
            "normal" => Distribution::Normal { mu: p, sigma: q },
            "lognormal" => Distribution::LogNormal { mu: p, sigma: q },
            k => return Err(bad(format!("unknown distribution '{k}' ({usage})"))),
        };
        Ok(Sample { name, distribution })
    }
}

fn split_name(text: &str) -> Option<(String, &str)> {
    let (n, rest) = text.split_once('=')?;
    let n = n.trim();
    (!n.is_empty()).then(|| (n.to_string(), rest.trim()))
}

/// How a run's output trajectory becomes one number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Reduce {
    /// The value at the stop time (the last row).
    #[default]
    Final,
    /// The largest value over all rows (communication points and event rows).
    Max,
    /// The smallest value over all rows.
    Min,
    /// The time average `(1 / (tf - t0)) * integral of y dt` by the trapezoidal rule over
    /// the rows (an event's two rows at one time add nothing).
    Mean,
}

impl Reduce {
    /// Parses `final`, `max`, `min` or `mean`.
    pub fn parse(text: &str) -> Result<Reduce> {
        match text.trim() {
            "final" => Ok(Reduce::Final),
            "max" => Ok(Reduce::Max),
            "min" => Ok(Reduce::Min),
            "mean" => Ok(Reduce::Mean),
            _ => Err(Error::Spec {
                what: "--reduce",
                text: text.to_string(),
                message: "expected final, max, min or mean".into(),
            }),
        }
    }
}

/// What to run: the model's base settings, the variables, and what to keep of each run.
#[derive(Clone, Debug, Default)]
pub struct Spec {
    /// The settings every run starts from (times, step, tolerance, fixed start values).
    pub settings: Settings,
    /// Grid variables (cartesian product, the last fastest).
    pub grid: Vec<Grid>,
    /// Random variables, drawn `samples` times per grid point.
    pub sample: Vec<Sample>,
    /// Draws per grid point (at least 1; replicates when only `seed_parameter` is random).
    pub samples: usize,
    /// The sweep's seed.
    pub seed: u64,
    /// A model parameter set to a fresh integer seed in `[0, 2^31)` for each run.
    pub seed_parameter: Option<String>,
    /// The outputs to keep (empty: every result column of the model).
    pub outputs: Vec<String>,
    /// How each output becomes one number.
    pub reduce: Reduce,
    /// A new instance for every run, instead of resetting each thread's instance between
    /// runs (for an FMU whose `fmi2Reset` / `fmi3Reset` cannot be trusted; the results are
    /// the same either way for an FMU that resets as the standard asks).
    pub fresh_instances: bool,
}

impl Spec {
    /// The number of runs: grid points times samples.
    pub fn num_runs(&self) -> usize {
        self.grid.iter().map(|g| g.n).product::<usize>() * self.samples.max(1)
    }

    /// The names of the parameter columns: grid variables, random variables, the seed
    /// parameter.
    pub fn parameter_names(&self) -> Vec<String> {
        self.grid
            .iter()
            .map(|g| g.name.clone())
            .chain(self.sample.iter().map(|s| s.name.clone()))
            .chain(self.seed_parameter.clone())
            .collect()
    }

    /// The values of run `r`'s variables, in [`Spec::parameter_names`]' order.
    pub fn parameters(&self, r: usize) -> Vec<f64> {
        let samples = self.samples.max(1);
        let mut point = r / samples;
        let mut values = vec![0.0; self.grid.len()];
        for (g, v) in self.grid.iter().zip(values.iter_mut()).rev() {
            *v = g.value(point % g.n);
            point /= g.n;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(r as u64);
        values.extend(self.sample.iter().map(|s| s.distribution.draw(&mut rng)));
        if self.seed_parameter.is_some() {
            values.push(f64::from(rng.next_u32() >> 1));
        }
        values
    }

    /// The settings of run `r`: the base settings with the run's variables as start values.
    pub fn settings(&self, r: usize) -> Settings {
        self.settings_with(&self.parameter_names(), &self.parameters(r))
    }

    /// The base settings with `values` of the variables `names` as start values.
    fn settings_with(&self, names: &[String], values: &[f64]) -> Settings {
        let mut s = self.settings.clone();
        s.start_values.extend(
            names
                .iter()
                .cloned()
                .zip(values.iter().map(|&v| StartValue::Number(v))),
        );
        s
    }

    fn check(&self) -> Result<()> {
        let names = self.parameter_names();
        for (k, n) in names.iter().enumerate() {
            if names[..k].contains(n) {
                return Err(Error::Spec {
                    what: "variable",
                    text: n.clone(),
                    message: "given twice".into(),
                });
            }
        }
        Ok(())
    }
}

/// One run's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The run's index.
    pub run: usize,
    /// The variables' values ([`Spec::parameter_names`]).
    pub parameters: Vec<f64>,
    /// The reduced outputs ([`Table::output_names`]); `NaN` for a failed run.
    pub outputs: Vec<f64>,
    /// Why the run failed (the master's message), if it did.
    pub error: Option<String>,
}

/// The results of a sweep (or of a batch of its runs): one row per run, in run order.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The variables.
    pub parameter_names: Vec<String>,
    /// The outputs kept.
    pub output_names: Vec<String>,
    /// The runs.
    pub rows: Vec<RunResult>,
}

impl Table {
    /// The runs that failed.
    pub fn failures(&self) -> impl Iterator<Item = &RunResult> {
        self.rows.iter().filter(|r| r.error.is_some())
    }

    /// Writes CSV: `run`, the variables, the outputs, `error` (empty for a run that worked);
    /// numbers in Rust's shortest round-trip form.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let err = |e: std::io::Error| Error::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let f = std::fs::File::create(path).map_err(err)?;
        let mut w = std::io::BufWriter::new(f);
        let header: Vec<String> = std::iter::once("run".to_string())
            .chain(self.parameter_names.iter().cloned())
            .chain(self.output_names.iter().cloned())
            .chain(std::iter::once("error".to_string()))
            .map(|n| quote(&n))
            .collect();
        writeln!(w, "{}", header.join(",")).map_err(err)?;
        let mut line = String::new();
        for r in &self.rows {
            line.clear();
            let _ = write!(line, "{}", r.run);
            for v in r.parameters.iter().chain(&r.outputs) {
                let _ = write!(line, ",{v:?}");
            }
            line.push(',');
            if let Some(e) = &r.error {
                line.push_str(&quote(e));
            }
            writeln!(w, "{line}").map_err(err)?;
        }
        w.flush().map_err(err)
    }
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// How a sweep shows its progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Hidden,
    /// A bar with the runs done, runs per second and the time left on standard error (when
    /// it is a terminal); failures are printed above it with their parameters.
    Bar,
}

/// The output columns a sweep keeps: `spec.outputs` checked against the model's result
/// columns (all of them when empty), by setting up run 0, after checking every variable name
/// against the model.
pub fn output_names(model: &Model, spec: &Spec) -> Result<(Vec<String>, Vec<usize>)> {
    spec.check()?;
    for n in spec.parameter_names() {
        model.check_variable(&n)?;
    }
    let probe = model.prepare(&spec.settings(0))?;
    if spec.outputs.is_empty() {
        return Ok((probe.names.clone(), (0..probe.names.len()).collect()));
    }
    let idx = spec
        .outputs
        .iter()
        .map(|o| {
            probe
                .names
                .iter()
                .position(|n| n == o)
                .ok_or_else(|| Error::Spec {
                    what: "--outputs",
                    text: o.clone(),
                    message: format!(
                        "{} has no result column of this name (it has: {})",
                        model.path().display(),
                        probe.names.join(", ")
                    ),
                })
        })
        .collect::<Result<_>>()?;
    Ok((spec.outputs.clone(), idx))
}

/// Runs `runs` of the sweep on `jobs` threads (0: one per core; one when the model says
/// `canBeInstantiatedOnlyOncePerProcess`), each thread with its own instance of `model`,
/// reset between runs (see the [crate docs](crate)). Fails before any run on a setup error;
/// a run's failure is kept in its row.
pub fn run(
    model: &Model,
    spec: &Spec,
    runs: Range<usize>,
    jobs: usize,
    progress: Progress,
) -> Result<Table> {
    let (output_names, columns) = output_names(model, spec)?;
    let jobs = if model.parallel_instances() { jobs } else { 1 };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::Pool {
            jobs,
            message: e.to_string(),
        })?;
    let bar = match progress {
        Progress::Hidden => ProgressBar::hidden(),
        Progress::Bar => ProgressBar::with_draw_target(
            Some(runs.len() as u64),
            ProgressDrawTarget::stderr_with_hz(10),
        ),
    };
    if let Ok(style) = ProgressStyle::with_template(
        "[{bar:30}] {pos}/{len} runs  {per_sec}  {elapsed} elapsed, {eta} left",
    ) {
        bar.set_style(style.progress_chars("#> "));
    }
    let names = spec.parameter_names();
    let report = Mutex::new(());
    let rows: Vec<RunResult> = pool.install(|| {
        runs.clone()
            .into_par_iter()
            .map_init(Reused::default, |reused, r| {
                let row = run_one(model, spec, r, &columns, &names, reused);
                if let Some(e) = &row.error {
                    let _guard = report.lock();
                    let params: Vec<String> = names
                        .iter()
                        .zip(&row.parameters)
                        .map(|(n, v)| format!("{n}={v}"))
                        .collect();
                    bar.suspend(|| eprintln!("run {r} ({}) failed: {e}", params.join(", ")));
                }
                bar.inc(1);
                row
            })
            .collect()
    });
    bar.finish_and_clear();
    Ok(Table {
        parameter_names: names,
        output_names,
        rows,
    })
}

/// A worker's model kept between its runs: the master and instance of its last run if that
/// run succeeded (a failed run's instance is dropped, never reset).
#[derive(Default)]
struct Reused(Option<Prepared>);

impl Reused {
    /// The model ready for a run with `settings`: the kept one reset
    /// ([`Model::reprepare`]) when it can be, else a new one ([`Model::prepare`]; also when
    /// the FMU fails to reset, or with [`Spec::fresh_instances`]).
    fn take(&mut self, model: &Model, settings: &Settings, fresh: bool) -> Result<Prepared> {
        if let Some(mut p) = self.0.take() {
            if !fresh && matches!(model.reprepare(&mut p, settings), Ok(true)) {
                return Ok(p);
            }
        }
        Ok(model.prepare(settings)?)
    }
}

/// Runs run `r`, reducing the result columns `columns`, on `reused`'s model (kept there for
/// the next run if this one succeeds).
fn run_one(
    model: &Model,
    spec: &Spec,
    r: usize,
    columns: &[usize],
    names: &[String],
    reused: &mut Reused,
) -> RunResult {
    let parameters = spec.parameters(r);
    let settings = spec.settings_with(names, &parameters);
    let mut acc = Reducer::new(spec.reduce, columns.len());
    let outcome = reused
        .take(model, &settings, spec.fresh_instances)
        .and_then(|mut p| {
            let (t0, tf) = (p.options.start_time, p.options.stop_time);
            p.master
                .run(&p.options, &mut |t, y| {
                    acc.push(t, columns.iter().map(|&c| y[c]));
                    Ok(())
                })
                .map_err(Error::from)?;
            reused.0 = Some(p);
            Ok(acc.finish(t0, tf))
        });
    match outcome {
        Ok(outputs) => RunResult {
            run: r,
            parameters,
            outputs,
            error: None,
        },
        Err(e) => RunResult {
            run: r,
            parameters,
            outputs: vec![f64::NAN; columns.len()],
            error: Some(e.to_string()),
        },
    }
}

/// Folds rows into one number per column.
struct Reducer {
    how: Reduce,
    value: Vec<f64>,
    last: Vec<f64>,
    last_t: Option<f64>,
}

impl Reducer {
    fn new(how: Reduce, n: usize) -> Self {
        let init = match how {
            Reduce::Max => f64::NEG_INFINITY,
            Reduce::Min => f64::INFINITY,
            Reduce::Final | Reduce::Mean => 0.0,
        };
        Reducer {
            how,
            value: vec![init; n],
            last: vec![f64::NAN; n],
            last_t: None,
        }
    }

    fn push(&mut self, t: f64, y: impl Iterator<Item = f64>) {
        for ((v, l), y) in self.value.iter_mut().zip(self.last.iter_mut()).zip(y) {
            match self.how {
                Reduce::Final => *v = y,
                Reduce::Max => *v = v.max(y),
                Reduce::Min => *v = v.min(y),
                Reduce::Mean => {
                    if let Some(t1) = self.last_t {
                        *v += 0.5 * (t - t1) * (y + *l);
                    }
                }
            }
            *l = y;
        }
        self.last_t = Some(t);
    }

    fn finish(self, t0: f64, tf: f64) -> Vec<f64> {
        match self.how {
            Reduce::Mean => {
                let span = self.last_t.map_or(tf, |t| t.max(t0)) - t0;
                self.value
                    .into_iter()
                    .map(|v| if span > 0.0 { v / span } else { f64::NAN })
                    .collect()
            }
            _ => self.value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_and_samples_parse_and_refuse_with_the_text() {
        let g = Grid::parse("e=0.5:0.9:5").unwrap();
        assert_eq!((g.lo, g.hi, g.n), (0.5, 0.9, 5));
        assert_eq!(g.value(0), 0.5);
        assert_eq!(g.value(4), 0.9);
        assert!((g.value(2) - 0.7).abs() < 1e-15);
        let e = Grid::parse("e=0.5:0.9").unwrap_err().to_string();
        assert_eq!(e, "--grid 'e=0.5:0.9': expected NAME=LO:HI:N");
        assert!(Grid::parse("e=0:1:0").is_err());
        assert_eq!(
            Sample::parse("x = normal(1, 0.5)").unwrap().distribution,
            Distribution::Normal {
                mu: 1.0,
                sigma: 0.5
            }
        );
        let e = Sample::parse("x=uniform(2,1)").unwrap_err().to_string();
        assert!(e.contains("needs a < b"), "{e}");
        let e = Sample::parse("x=cauchy(0,1)").unwrap_err().to_string();
        assert!(e.contains("unknown distribution 'cauchy'"), "{e}");
        assert!(Reduce::parse("median").is_err());
    }

    #[test]
    fn runs_enumerate_the_grid_last_fastest_and_draws_depend_on_seed_and_index_only() {
        let spec = Spec {
            grid: vec![
                Grid::parse("a=0:1:2").unwrap(),
                Grid::parse("b=10:30:3").unwrap(),
            ],
            sample: vec![Sample::parse("c=uniform(0,1)").unwrap()],
            samples: 4,
            seed: 7,
            seed_parameter: Some("seed".into()),
            ..Spec::default()
        };
        assert_eq!(spec.num_runs(), 24);
        assert_eq!(spec.parameter_names(), ["a", "b", "c", "seed"]);
        // Run 13 = grid point 3 = (a index 1, b index 0), draw 1.
        let p = spec.parameters(13);
        assert_eq!(&p[..2], &[1.0, 10.0]);
        assert!((0.0..1.0).contains(&p[2]));
        assert!(p[3] >= 0.0 && p[3] < 2f64.powi(31) && p[3].fract() == 0.0);
        // The same run gives the same numbers however often it is computed; other runs and
        // another seed give others.
        assert_eq!(spec.parameters(13), p);
        assert_ne!(spec.parameters(12)[2], p[2]);
        let other = Spec {
            seed: 8,
            ..spec.clone()
        };
        assert_ne!(other.parameters(13)[2], p[2]);
    }

    #[test]
    fn the_reductions_follow_their_definitions() {
        let rows = [(0.0, 1.0), (1.0, 3.0), (1.0, -1.0), (2.0, 1.0)];
        let reduce = |how| {
            let mut r = Reducer::new(how, 1);
            for (t, y) in rows {
                r.push(t, std::iter::once(y));
            }
            r.finish(0.0, 2.0)[0]
        };
        assert_eq!(reduce(Reduce::Final), 1.0);
        assert_eq!(reduce(Reduce::Max), 3.0);
        assert_eq!(reduce(Reduce::Min), -1.0);
        // (1 + 3) / 2 over [0, 1], nothing at the event, (-1 + 1) / 2 over [1, 2].
        assert_eq!(reduce(Reduce::Mean), 1.0);
    }
}
