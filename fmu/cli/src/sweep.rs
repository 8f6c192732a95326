//! `drake sweep`: many runs of one FMU or SSP over a grid and/or random draws of parameters,
//! start values and seeds, on all cores (the engine is `drake_sweep`, which the Python
//! package shares).
//!
//! ```text
//! drake sweep BouncingBall.fmu --grid e=0.5:0.9:41 --outputs h --reduce max --jobs 2 -o e.csv
//! drake sweep Pendulum.fmu --grid damping=0:1:11 --sample state.theta=normal(0.5,0.1) \
//!     --samples 100 --seed 1 --stop-time 5 --output pendulum.csv
//! drake sweep LinearGaussian.fmu --seed-parameter seed --samples 1000 --seed 3 -o mc.csv
//! ```

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;

use drake_fmu::import::guard;
use drake_fmu::simulation::Model;
use drake_sweep::{Grid, Progress, Reduce, Sample, Spec};

use crate::simulate::SimulateArgs;

/// Arguments of `drake sweep`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// A grid variable `NAME=LO:HI:N` (N values from LO to HI); repeatable, the runs are the
    /// cartesian product (the last grid varies fastest).
    #[arg(long, value_name = "NAME=LO:HI:N")]
    pub grid: Vec<String>,
    /// A random variable `NAME=uniform(A,B)`, `NAME=normal(MU,SIGMA)` or
    /// `NAME=lognormal(MU,SIGMA)`, drawn --samples times per grid point; repeatable.
    #[arg(long, value_name = "NAME=DIST(P,Q)")]
    pub sample: Vec<String>,
    /// Draws per grid point (default 1; with only --seed-parameter: replicates).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub samples: usize,
    /// The sweep's seed: run r's draws come from (seed, r), whatever --jobs is.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A model parameter (e.g. LinearGaussian's `seed`) set to a fresh integer seed per run.
    #[arg(long, value_name = "NAME")]
    pub seed_parameter: Option<String>,
    /// Outputs to keep (comma-separated; default: every result column).
    #[arg(long, value_name = "NAME,...", value_delimiter = ',')]
    pub outputs: Vec<String>,
    /// How a run's trajectory becomes one number per output: final, max, min or mean (time
    /// average).
    #[arg(long, default_value = "final")]
    pub reduce: String,
    /// Parallel runs (0: one per core).
    #[arg(long, short, default_value_t = 0)]
    pub jobs: usize,
    /// A new FMU instance for every run (by default each job resets its Co-Simulation
    /// instance between runs, which gives the same results for an FMU whose fmi2Reset /
    /// fmi3Reset works as the standard asks; use this for one whose reset does not).
    #[arg(long)]
    pub fresh_instances: bool,
    /// Every run's settings: the model, times, step, tolerance, fixed --start values
    /// (`drake simulate`'s options; --output names the results table, CSV).
    #[command(flatten)]
    pub simulate: SimulateArgs,
}

impl SweepArgs {
    /// The sweep these arguments describe.
    pub fn spec(&self) -> anyhow::Result<Spec> {
        if self.simulate.plot.is_some() {
            bail!("--plot: a sweep writes a table (--output results.csv), not a plot");
        }
        if self.samples == 0 {
            bail!("--samples 0: a sweep needs at least one draw per grid point");
        }
        Ok(Spec {
            settings: self.simulate.settings()?,
            grid: self
                .grid
                .iter()
                .map(|g| Grid::parse(g))
                .collect::<Result<_, _>>()?,
            sample: self
                .sample
                .iter()
                .map(|s| Sample::parse(s))
                .collect::<Result<_, _>>()?,
            samples: self.samples,
            seed: self.seed,
            seed_parameter: self.seed_parameter.clone(),
            outputs: self.outputs.clone(),
            reduce: Reduce::parse(&self.reduce)?,
            fresh_instances: self.fresh_instances,
        })
    }
}

/// Runs `drake sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    guard::install_crash_handler();
    let started = std::time::Instant::now();
    let spec = args.spec()?;
    let path = &args.simulate.model;
    let out: PathBuf = args
        .simulate
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("sweep.csv"));
    if out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
    {
        bail!(
            "{}: drake sweep writes CSV (give a .csv file; pandas.read_csv(...).to_parquet(...) converts)",
            out.display()
        );
    }
    let model = Model::open(path)?;
    let n = spec.num_runs();
    let progress = if args.simulate.no_progress {
        Progress::Hidden
    } else {
        Progress::Bar
    };
    let table = drake_sweep::run(&model, &spec, 0..n, args.jobs, progress)
        .with_context(|| format!("sweeping {}", path.display()))?;
    table.write_csv(&out)?;
    let failed = table.failures().count();
    eprintln!(
        "{}: {n} runs in {:.3} s{}; results in {}",
        path.display(),
        started.elapsed().as_secs_f64(),
        if failed > 0 {
            format!(" ({failed} failed: see the error column)")
        } else {
            String::new()
        },
        out.display()
    );
    if failed == n {
        bail!("{}: every run failed", path.display());
    }
    Ok(())
}
