//! `drake simulate`: runs an FMU or an SSP in the master (a Model Exchange FMU is a unit whose
//! core simulator integrates it between communication points) and writes the results as CSV
//! (fmpy's layout: a quoted header `"time","name",...`; numbers in their shortest round-trip
//! form, see [`write_number`]) and plots.
//!
//! ```text
//! drake simulate BouncingBall.fmu --stop-time 3 --step-size 0.01 --output bb.csv --plot bb.svg
//! drake simulate Lag.fmu --interface me --start T=2 --input u.csv --output lag.csv
//! drake simulate loop.ssp --stop-time 10 --loop-solver newton --output loop.csv
//! ```
//!
//! Rows are handed to a CSV writer thread as they are computed (at least every 0.2 s), so a
//! run that fails keeps its results so far; the error names the file, the component and the
//! variable.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, ValueEnum};

use drake_core::{Frame, PlotOptions, Trajectory};

use drake_fmu::import::{guard, Interface};
use drake_fmu::master::{LoopSolver, Order};
use drake_fmu::simulation::{parse_start, InputTable, Model, Prepared, Settings};

/// The interface to simulate an FMU with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InterfaceArg {
    /// Co-Simulation (the FMU steps itself; the master exchanges values).
    Cs,
    /// Model Exchange (the core simulator integrates and handles events).
    Me,
}

/// Stepping order of the master.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OrderArg {
    /// Gauss-Seidel in the order of the dependency graph.
    GaussSeidel,
    /// Jacobi (all units read the values at the start of the step).
    Jacobi,
}

/// Loop solver of the master.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LoopSolverArg {
    /// No iteration (algebraic loops are refused).
    None,
    /// Fixed-point iteration with rollback.
    FixedPoint,
    /// Newton iteration with rollback.
    Newton,
}

/// Arguments of `drake simulate` (negative numbers are values: `--start-time -1`).
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// The FMU (.fmu), SSP (.ssp) or system structure description (.ssd).
    pub model: PathBuf,
    /// Stop time (default: the default experiment's, else 1).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Start time (default: the default experiment's, else 0).
    #[arg(long)]
    pub start_time: Option<f64>,
    /// Communication step and output interval (default: the FMU's default experiment, else
    /// (stop - start) / 500).
    #[arg(long)]
    pub step_size: Option<f64>,
    /// A start value or parameter, `name=value` (SSP: `component.name=value`); repeatable.
    #[arg(long = "start", value_name = "NAME=VALUE")]
    pub start: Vec<String>,
    /// Input signals: a CSV file with a `time` column and one column per input (SSP:
    /// `component.input`), interpolated linearly.
    #[arg(long, value_name = "CSV")]
    pub input: Option<PathBuf>,
    /// Where to write the results (CSV).
    #[arg(long, short, value_name = "CSV")]
    pub output: Option<PathBuf>,
    /// Where to draw the results (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// FMU interface (default: Co-Simulation when the FMU has it).
    #[arg(long, value_enum)]
    pub interface: Option<InterfaceArg>,
    /// Stepping order of the master.
    #[arg(long, value_enum, default_value = "gauss-seidel")]
    pub order: OrderArg,
    /// Solver of loops between components.
    #[arg(long, value_enum, default_value = "none")]
    pub loop_solver: LoopSolverArg,
    /// Step-size control with this tolerance (needs FMUs that can roll back).
    #[arg(long, value_name = "TOL")]
    pub step_control: Option<f64>,
    /// Relative tolerance of the FMUs' solvers. Every FMU gets it through fmi2SetupExperiment
    /// (toleranceDefined = true): a Co-Simulation FMU and each SSP component for its own
    /// solver; a Model Exchange FMU too, and our integrator of it uses rtol = atol = TOL
    /// (absolute on the states). Default: each FMU's default experiment tolerance (a
    /// Co-Simulation FMU without one gets none; the Model Exchange integrator 1e-6). Not the
    /// master's step-size control tolerance (--step-control).
    #[arg(long, value_name = "TOL")]
    pub tolerance: Option<f64>,
    /// Do not record event instants. By default, as fmpy, each event inside a communication
    /// step of a Model Exchange FMU gets two rows at its time, the values just before and just
    /// after it (an event on a communication point: the row before it, then the point's row).
    /// Co-Simulation FMUs do not tell their events: their rows are the communication points.
    #[arg(long)]
    pub no_events: bool,
    /// Variables to record besides the outputs (SSP: `component.name`); repeatable.
    #[arg(long, value_name = "NAME")]
    pub record: Vec<String>,
    /// Let the FMUs log and print their messages.
    #[arg(long)]
    pub log: bool,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Threads stepping the components (SSP, Jacobi order): a Jacobi step's FMUs step in
    /// parallel, with results identical to one thread; FMUs that say
    /// canBeInstantiatedOnlyOncePerProcess stay on the main thread.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: u32,
}

/// The result rows: kept in one preallocated row-major table (times and a flat block of
/// values) when asked (for a plot or the table printed), and streamed as CSV (fmpy's layout)
/// by a background thread that formats whole chunks of rows, so the master's thread only
/// copies numbers.
pub struct Results {
    names: Vec<String>,
    csv: Option<CsvStream>,
    times: Vec<f64>,
    values: Vec<f64>,
    keep: bool,
    last_t: Option<f64>,
}

/// Rows a CSV chunk holds at most (fewer for wide rows: about 16k numbers a chunk).
const CHUNK_NUMBERS: usize = 16 * 1024;

/// A chunk is handed to the writer at least this often, so a run that fails or is killed
/// keeps its rows up to a recent time.
const CHUNK_AGE: f64 = 0.2;

/// The CSV stream: the chunk being filled (rows of `time, values...`), the channel to the
/// writer thread and back (chunks are reused, so a run allocates a few chunks in all).
struct CsvStream {
    path: PathBuf,
    width: usize,
    rows_per_chunk: usize,
    chunk: Vec<f64>,
    to_writer: Option<std::sync::mpsc::SyncSender<Vec<f64>>>,
    from_writer: std::sync::mpsc::Receiver<Vec<f64>>,
    writer: Option<std::thread::JoinHandle<std::io::Result<()>>>,
    last_send: Instant,
}

impl CsvStream {
    fn create(path: &Path, names: &[String]) -> anyhow::Result<CsvStream> {
        let mut f = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let header: Vec<String> = std::iter::once("time".to_string())
            .chain(names.iter().cloned())
            .map(|n| format!("\"{n}\""))
            .collect();
        writeln!(f, "{}", header.join(","))
            .with_context(|| format!("writing {}", path.display()))?;
        let width = names.len() + 1;
        let (to_writer, chunks) = std::sync::mpsc::sync_channel::<Vec<f64>>(2);
        let (give_back, from_writer) = std::sync::mpsc::channel();
        let writer = std::thread::Builder::new()
            .name("drake-csv".into())
            .spawn(move || -> std::io::Result<()> {
                let mut text = Vec::new();
                for mut chunk in chunks {
                    text.clear();
                    for row in chunk.chunks(width) {
                        write_number(&mut text, row[0]);
                        for v in &row[1..] {
                            text.push(b',');
                            write_number(&mut text, *v);
                        }
                        text.push(b'\n');
                    }
                    f.write_all(&text)?;
                    chunk.clear();
                    let _ = give_back.send(chunk);
                }
                f.flush()
            })
            .context("cannot start the CSV writer thread")?;
        let rows_per_chunk = (CHUNK_NUMBERS / width).max(1);
        Ok(CsvStream {
            path: path.to_path_buf(),
            width,
            rows_per_chunk,
            chunk: Vec::with_capacity(rows_per_chunk * width),
            to_writer: Some(to_writer),
            from_writer,
            writer: Some(writer),
            last_send: Instant::now(),
        })
    }

    #[inline]
    fn push(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.chunk.push(t);
        self.chunk.extend_from_slice(values);
        if self.chunk.len() >= self.rows_per_chunk * self.width
            || self.last_send.elapsed().as_secs_f64() > CHUNK_AGE
        {
            self.send()?;
        }
        Ok(())
    }

    /// Hands the chunk to the writer (and takes an empty one back, or a new one).
    fn send(&mut self) -> std::io::Result<()> {
        self.last_send = Instant::now();
        if self.chunk.is_empty() {
            return Ok(());
        }
        let next = self
            .from_writer
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(self.rows_per_chunk * self.width));
        let full = std::mem::replace(&mut self.chunk, next);
        let sent = self.to_writer.as_ref().map(|w| w.send(full).is_ok());
        if sent == Some(true) {
            Ok(())
        } else {
            // The writer stopped: its error says why.
            self.close()
        }
    }

    /// Writes what is left and waits for the writer.
    fn close(&mut self) -> std::io::Result<()> {
        if !self.chunk.is_empty() {
            if let Some(w) = &self.to_writer {
                let full = std::mem::take(&mut self.chunk);
                let _ = w.send(full);
            }
        }
        self.to_writer = None;
        match self.writer.take().map(|h| h.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(std::io::Error::other("the CSV writer thread panicked")),
            None => Ok(()),
        }
    }
}

impl Results {
    /// Results with columns `names` (after `time`), written to `csv` if given, kept in memory
    /// if `keep` (room for `rows` rows reserved).
    pub fn new(
        names: Vec<String>,
        csv: Option<&Path>,
        keep: bool,
        rows: usize,
    ) -> anyhow::Result<Self> {
        let csv = csv.map(|p| CsvStream::create(p, &names)).transpose()?;
        // At most 32 MB reserved (a longer run grows the table).
        let rows = rows.min((1 << 22) / names.len().max(1));
        let (times, values) = if keep {
            (
                Vec::with_capacity(rows),
                Vec::with_capacity(rows * names.len()),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Results {
            names,
            csv,
            times,
            values,
            keep,
            last_t: None,
        })
    }

    /// Appends a row.
    #[inline]
    pub fn push(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.last_t = Some(t);
        if let Some(w) = self.csv.as_mut() {
            w.push(t, values)?;
        }
        if self.keep {
            self.times.push(t);
            self.values.extend_from_slice(values);
        }
        Ok(())
    }

    /// The times of the rows kept.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Row `k` of the rows kept.
    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.names.len();
        &self.values[k * w..(k + 1) * w]
    }

    /// The time of the last row.
    pub fn last_time(&self) -> Option<f64> {
        self.last_t
    }

    /// Writes the rest of the CSV file and draws the plot (if asked and there are rows).
    pub fn finish(&mut self, plot: Option<&Path>, title: &str) -> anyhow::Result<()> {
        if let Some(w) = self.csv.as_mut() {
            let path = w.path.clone();
            w.close()
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if let Some(plot) = plot {
            if self.times.len() >= 2 && !self.names.is_empty() {
                let frame = Frame::new("results", self.names.iter().cloned());
                let rows: Vec<Vec<f64>> = (0..self.times.len())
                    .map(|k| self.row(k).to_vec())
                    .collect();
                let traj = Trajectory::from_samples(frame, &self.times, &rows, false)?;
                traj.plot(
                    plot,
                    &PlotOptions {
                        title: title.to_string(),
                        ..Default::default()
                    },
                )?;
            }
        }
        Ok(())
    }
}

/// `%.16g` (as C's printf and fmpy write it), for what people read (`drake info`).
pub fn format_g16(v: f64) -> String {
    let mut s = Vec::new();
    write_g16(&mut s, v);
    String::from_utf8(s).expect("ASCII digits")
}

/// Appends the values both number formats write alike, zero as `0` (`-0` too) and the
/// non-finite ones as `nan`, `inf`, `-inf`; `false` (nothing written) for any other value.
fn write_special(out: &mut Vec<u8>, v: f64) -> bool {
    if v == 0.0 {
        out.push(b'0');
    } else if v.is_nan() {
        out.extend_from_slice(b"nan");
    } else if v.is_infinite() {
        out.extend_from_slice(if v > 0.0 { b"inf" } else { b"-inf" });
    } else {
        return false;
    }
    true
}

/// Appends `v` as `%.16g` (as fmpy writes it) to `out`, allocating nothing beyond `out`.
pub fn write_g16(out: &mut Vec<u8>, v: f64) {
    use std::io::Write as _;
    if write_special(out, v) {
        return;
    }
    // Trailing zeros of a fraction go, then a trailing point.
    fn trim(out: &mut Vec<u8>, start: usize) {
        if out[start..].contains(&b'.') {
            while out.last() == Some(&b'0') {
                out.pop();
            }
            if out.last() == Some(&b'.') {
                out.pop();
            }
        }
    }
    let start = out.len();
    let exp = v.abs().log10().floor() as i32;
    if (-5..16).contains(&exp) {
        let decimals = (15 - exp).max(0) as usize;
        write!(out, "{v:.decimals$}").expect("writing to memory");
        trim(out, start);
    } else {
        write!(out, "{v:.15e}").expect("writing to memory");
        let at = start
            + out[start..]
                .iter()
                .position(|&c| c == b'e')
                .expect("an exponent");
        let e: i32 = std::str::from_utf8(&out[at + 1..])
            .expect("ASCII")
            .parse()
            .expect("an exponent");
        out.truncate(at);
        trim(out, start);
        write!(out, "e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs()).expect("writing to memory");
    }
}

/// Appends `v` to `out` as the shortest decimal that reads back as the same double (zmij's
/// Schubfach: `0.1`, `1e-7`, `1.2345678901234567`), a whole number without `.0` (`3`, `-0`
/// as `0`), non-finite values as `nan`, `inf`, `-inf`; allocating nothing beyond `out`. A
/// CSV of `drake simulate` so gives back every value bit for bit (fmpy's `%.16g` keeps 16
/// digits and does not), and formats ten times faster than `%.16g`'s exact rounding.
pub fn write_number(out: &mut Vec<u8>, v: f64) {
    if write_special(out, v) {
        return;
    }
    let mut b = zmij::Buffer::new();
    let s = b.format_finite(v);
    out.extend_from_slice(s.strip_suffix(".0").unwrap_or(s).as_bytes());
}

/// A progress bar on standard error, drawn at most 10 times a second, only on a terminal
/// and only for runs that take longer than half a second.
pub struct Progress {
    t0: f64,
    tf: f64,
    start: Instant,
    last: Instant,
    enabled: bool,
    drawn: bool,
}

impl Progress {
    /// A bar for `[t0, tf]`.
    pub fn new(t0: f64, tf: f64, enabled: bool) -> Self {
        let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
        Progress {
            t0,
            tf,
            start: Instant::now(),
            last: Instant::now(),
            enabled: enabled && tty,
            drawn: false,
        }
    }

    /// Reports the time reached.
    #[inline]
    pub fn update(&mut self, t: f64) {
        if !self.enabled
            || self.last.elapsed().as_millis() < 100
            || self.start.elapsed().as_millis() < 500
        {
            return;
        }
        self.last = Instant::now();
        let f = if self.tf > self.t0 {
            ((t - self.t0) / (self.tf - self.t0)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let n = (f * 30.0) as usize;
        eprint!(
            "\r[{}{}] {:5.1}%  t = {t:.6}  ({:.1} s)",
            "#".repeat(n),
            " ".repeat(30 - n),
            f * 100.0,
            self.start.elapsed().as_secs_f64()
        );
        self.drawn = true;
    }

    /// Clears the bar.
    pub fn done(&mut self) {
        if self.drawn {
            eprintln!();
            self.drawn = false;
        }
    }
}

/// Runs `drake simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    guard::install_crash_handler();
    let started = Instant::now();
    let (mut results, outcome) = simulate(args)?;
    let title = args
        .model
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let finish = results.finish(args.plot.as_deref(), &title);
    match outcome {
        Ok(summary) => {
            finish?;
            eprintln!(
                "{}: simulated to t = {}{} in {:.3} s{}",
                args.model.display(),
                summary.0,
                if summary.1 {
                    " (stopped by the model)"
                } else {
                    ""
                },
                started.elapsed().as_secs_f64(),
                args.output
                    .as_ref()
                    .map(|o| format!("; results in {}", o.display()))
                    .unwrap_or_default()
            );
            if args.output.is_none() && args.plot.is_none() {
                print_table(&results);
            }
            Ok(())
        }
        Err(e) => {
            let kept = match (&args.output, results.last_time()) {
                (Some(o), Some(t)) => format!(" (results up to t = {t} kept in {})", o.display()),
                _ => String::new(),
            };
            let _ = finish;
            Err(e.context(format!("{}{kept}", run_context(&args.model))))
        }
    }
}

fn print_table(results: &Results) {
    let ts = results.times();
    let header: Vec<String> = std::iter::once("time".to_string())
        .chain(results.names.iter().cloned())
        .collect();
    println!("{}", header.join(","));
    let step = (ts.len() / 20).max(1);
    for (k, t) in ts.iter().enumerate() {
        if k % step == 0 || k + 1 == ts.len() {
            let vals: Vec<String> = results.row(k).iter().map(|v| format_g16(*v)).collect();
            println!("{},{}", format_g16(*t), vals.join(","));
        }
    }
}

type Outcome = Result<(f64, bool), anyhow::Error>;

impl SimulateArgs {
    /// The settings of the run these arguments ask for.
    pub fn settings(&self) -> anyhow::Result<Settings> {
        Ok(Settings {
            start_time: self.start_time,
            stop_time: self.stop_time,
            step_size: self.step_size,
            start_values: self
                .start
                .iter()
                .map(|s| parse_start(s))
                .collect::<Result<Vec<_>, _>>()?,
            inputs: self
                .input
                .as_deref()
                .map(InputTable::read)
                .transpose()?
                .map(Arc::new),
            interface: self.interface.map(InterfaceArg::interface),
            order: self.order.order(),
            loop_solver: self.loop_solver.solver(),
            step_control: self.step_control,
            tolerance: self.tolerance,
            record_events: !self.no_events,
            record: self.record.clone(),
            log: self.log,
            threads: self.threads as usize,
        })
    }
}

impl InterfaceArg {
    /// The interface.
    pub fn interface(self) -> Interface {
        match self {
            InterfaceArg::Cs => Interface::CoSimulation,
            InterfaceArg::Me => Interface::ModelExchange,
        }
    }
}

impl OrderArg {
    /// The master's order.
    pub fn order(self) -> Order {
        match self {
            OrderArg::GaussSeidel => Order::GaussSeidel,
            OrderArg::Jacobi => Order::Jacobi,
        }
    }
}

impl LoopSolverArg {
    /// The master's loop solver.
    pub fn solver(self) -> LoopSolver {
        match self {
            LoopSolverArg::None => LoopSolver::None,
            LoopSolverArg::FixedPoint => LoopSolver::FixedPoint,
            LoopSolverArg::Newton => LoopSolver::Newton,
        }
    }
}

/// The context `drake simulate` gives an error of a run of `model` (what the Python package
/// says too).
pub fn run_context(model: &Path) -> String {
    format!("simulating {}", model.display())
}

fn simulate(args: &SimulateArgs) -> anyhow::Result<(Results, Outcome)> {
    let settings = args.settings()?;
    let model = Model::open(&args.model)?;
    let Prepared {
        mut master,
        names,
        options,
        ..
    } = model.prepare(&settings)?;
    let keep = args.plot.is_some() || args.output.is_none();
    let rows = (((options.stop_time - options.start_time) / options.step_size).ceil() as usize)
        .saturating_add(1)
        .min(1 << 24);
    let mut results = Results::new(names, args.output.as_deref(), keep, rows)?;
    let mut progress = Progress::new(options.start_time, options.stop_time, !args.no_progress);
    let r = master.run(&options, &mut |t, y| {
        progress.update(t);
        results.push(t, y).map_err(|e| {
            drake_fmu::import::Error::file(args.output.clone().unwrap_or_default(), e.to_string())
        })
    });
    progress.done();
    let outcome = r
        .map(|s| (s.final_time, s.stopped))
        .map_err(anyhow::Error::from);
    Ok((results, outcome))
}

#[cfg(test)]
mod tests {
    use super::write_number;

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        write_number(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    /// Every value reads back bit for bit (a splitmix64 stream of bit patterns, all
    /// exponents, subnormals included), whole numbers print without `.0`, and the special
    /// values as before.
    #[test]
    fn numbers_read_back_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut checked = 0;
        for _ in 0..200_000 {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            let v = f64::from_bits(z ^ (z >> 31));
            if !v.is_finite() {
                continue;
            }
            let t = text(v);
            let back: f64 = t.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} printed as {t}");
            checked += 1;
        }
        assert!(checked > 190_000);
        for (v, want) in [
            (0.0, "0"),
            (-0.0, "0"),
            (3.0, "3"),
            (-2.0, "-2"),
            (0.1, "0.1"),
            (1e-7, "1e-7"),
            (f64::NAN, "nan"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(text(v), want);
        }
        assert_eq!(
            text(f64::MIN_POSITIVE / 8.0).parse::<f64>().unwrap(),
            f64::MIN_POSITIVE / 8.0
        );
    }
}
