//! Benchmark: the elastic bouncing ball (cor = 1, r = 0, q(0) = 10, over 10 s) at
//! rtol = atol = 1e-10, against pydrake's runge_kutta5 with a witness function at accuracy
//! 1e-10 (`benchmarks/python/pydrake_bench.py --problems ball`).
//!
//! ```sh
//! cargo bench -p drake-examples --bench bouncing_ball
//! cargo bench -p drake-examples --bench bouncing_ball -- --pydrake-json out.json
//! ```
//!
//! Prints, per configuration: the median wall time of `simulate` over repetitions, accepted
//! steps, events and the error against the closed-form state at t = 10, then pydrake's numbers
//! and the ratio of the times. pydrake's numbers come from running the Python script when
//! `target/pyenv` exists (`scripts/python-env.sh` makes it), from `--pydrake-json FILE` when
//! given, or else from the snapshot `benchmarks/python/pydrake_bench.reference.json`
//! (another run on a machine of this project, marked as such).

#![forbid(unsafe_code)]

use drake_core::{simulate, Recording, SimulationOptions};
use drake_examples::bouncing_ball::{analytic, BouncingBall, G};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const Q0: f64 = 10.0;
const TF: f64 = 10.0;
const TOL: f64 = 1e-10;

/// Median wall time of `f` over at least 15 runs and at least 0.5 s of runs.
fn median_time(mut f: impl FnMut()) -> (f64, usize) {
    f();
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 15 || start.elapsed().as_secs_f64() < 0.5 {
        let t = Instant::now();
        f();
        times.push(t.elapsed().as_secs_f64());
        if times.len() >= 1_000_000 {
            break;
        }
    }
    times.sort_by(|a, b| a.total_cmp(b));
    (times[times.len() / 2], times.len())
}

struct Row {
    name: String,
    seconds: f64,
    repeats: usize,
    steps: u64,
    events: u64,
    error: f64,
}

fn run(name: &str, opts: SimulationOptions) -> Row {
    let ball = BouncingBall::elastic();
    let x0 = BouncingBall::state(Q0, 0.0);
    let sim = simulate(&ball, (0.0, TF), Some(&x0), &opts).expect("the ball simulates");
    let (q, v) = analytic::elastic_state(TF, Q0, G);
    let error = (sim.final_state[1] - q)
        .abs()
        .max((sim.final_state[2] - v).abs());
    let (seconds, repeats) = median_time(|| {
        let s = simulate(black_box(&ball), (0.0, TF), Some(&x0), &opts).unwrap();
        black_box(s.final_state);
    });
    Row {
        name: name.into(),
        seconds,
        repeats,
        steps: sim.stats.steps,
        events: sim.stats.events,
        error,
    }
}

/// pydrake's record for the ball at accuracy 1e-10: (seconds, steps, bounces, error, source).
struct Py {
    seconds: f64,
    steps: u64,
    bounces: u64,
    error: f64,
    source: String,
}

/// The value text of `"key": value` in a flat JSON object (arrays allowed as values).
fn field<'a>(obj: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!("\"{key}\"");
    let at = obj.find(&pat)? + pat.len();
    let rest = obj[at..].trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0i32;
    for (i, c) in rest.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    Some(rest.trim())
}

fn parse_pydrake(json: &str, source: String) -> Option<Py> {
    // The file is a list of flat records; split it at the records' closing braces.
    for obj in json.split('}') {
        let is_ball = field(obj, "problem").is_some_and(|p| p.trim_matches('"') == "ball");
        let acc: f64 = field(obj, "accuracy")
            .and_then(|a| a.parse().ok())
            .unwrap_or(0.0);
        if is_ball && (acc - TOL).abs() < 1e-15 {
            let num = |k: &str| field(obj, k).and_then(|v| v.parse::<f64>().ok());
            return Some(Py {
                seconds: num("seconds")?,
                steps: num("steps")? as u64,
                bounces: num("bounces").unwrap_or(f64::NAN) as u64,
                error: num("error")?,
                source,
            });
        }
    }
    None
}

fn pydrake(root: &Path, json_arg: Option<PathBuf>) -> Option<Py> {
    if let Some(p) = json_arg {
        let text = std::fs::read_to_string(&p).ok()?;
        return parse_pydrake(&text, format!("{}", p.display()));
    }
    let python = root.join("target/pyenv/bin/python");
    if python.exists() {
        let out = std::env::temp_dir().join(format!("pydrake_ball_{}.json", std::process::id()));
        let status = Command::new(&python)
            .arg(root.join("benchmarks/python/pydrake_bench.py"))
            .args(["--problems", "ball", "--accuracies", "1e-10", "--json"])
            .arg(&out)
            .current_dir(root)
            .stdout(std::process::Stdio::null())
            .status();
        if status.is_ok_and(|s| s.success()) {
            let text = std::fs::read_to_string(&out).ok()?;
            let _ = std::fs::remove_file(&out);
            return parse_pydrake(&text, "run now on this machine".into());
        }
        eprintln!("pydrake_bench.py failed; using the reference snapshot");
    }
    let snap = root.join("benchmarks/python/pydrake_bench.reference.json");
    let text = std::fs::read_to_string(&snap).ok()?;
    parse_pydrake(
        &text,
        "reference snapshot benchmarks/python/pydrake_bench.reference.json (another run)".into(),
    )
}

fn main() {
    let mut json_arg = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--pydrake-json" => json_arg = args.next().map(PathBuf::from),
            "--bench" => {} // passed by `cargo bench`
            other => {
                eprintln!("unknown argument {other}; usage: [--pydrake-json FILE]");
                std::process::exit(2);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace root")
        .to_path_buf();
    let base = SimulationOptions {
        recording: Recording::Off,
        ..SimulationOptions::with_tolerance(TOL)
    };
    let rows = vec![
        run("drake-rs DP45, no recording", base.clone()),
        run(
            "drake-rs DP45, no recording, max step 0.1",
            SimulationOptions {
                max_step: 0.1,
                ..base.clone()
            },
        ),
        run(
            "drake-rs DP45, dense recording",
            SimulationOptions {
                recording: Recording::Dense,
                ..base.clone()
            },
        ),
    ];
    let py = pydrake(&root, json_arg);

    println!(
        "Elastic bouncing ball (cor = 1, r = 0, q0 = 10, g = {G}), t in [0, {TF}], rtol = atol = {TOL:e}"
    );
    println!(
        "{:<44} {:>12} {:>8} {:>7} {:>7} {:>10} {:>9}",
        "configuration", "median s", "repeats", "steps", "events", "error", "pydrake/"
    );
    println!("{}", "-".repeat(103));
    for r in &rows {
        let ratio = py.as_ref().map_or("-".to_string(), |p| {
            format!("{:.0}x", p.seconds / r.seconds)
        });
        println!(
            "{:<44} {:>12.3e} {:>8} {:>7} {:>7} {:>10.2e} {:>9}",
            r.name, r.seconds, r.repeats, r.steps, r.events, r.error, ratio
        );
    }
    match &py {
        Some(p) => {
            println!(
                "{:<44} {:>12.3e} {:>8} {:>7} {:>7} {:>10.2e} {:>9}",
                "pydrake runge_kutta5 + witness, max step 0.1",
                p.seconds,
                "-",
                p.steps,
                p.bounces,
                p.error,
                "1x"
            );
            println!("pydrake numbers: {}", p.source);
            println!("(pydrake's ball is a Python LeafSystem: its derivative, witness and reset calls go through Python)");
        }
        None => println!("pydrake numbers: unavailable"),
    }
}
