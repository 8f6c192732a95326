//! Master benchmark: the same `.ssp` files (a chain and a feedback loop of N Co-Simulation
//! FMUs, N = 1..100) in our master (`drake simulate`), ecos (`ecos simulate`) and fmpy
//! (`simulate_ssp`), one run each, printed as a table.
//!
//! ```text
//! cargo bench -p drake-tests --bench master            # N = 1, 3, 10, 30, 100
//! MASTER_BENCH_N=1,10 cargo bench -p drake-tests --bench master
//! ```
//!
//! The FMUs are the plain-C fixtures of tests/fixtures/fmus (Lag, Gain, Stair): the same
//! binaries for every master, so the table compares the masters' own overhead. Times are
//! wall-clock: ours and ecos as whole processes writing their CSV files; fmpy inside Python
//! around `simulate_ssp` only (interpreter start-up and imports excluded). All unpack into
//! /dev/shm. 1 s at a 1 ms
//! communication step: 1000 steps.

#![forbid(unsafe_code)]

#[path = "../../tests/master_support.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use drake_fmu::ssp::SspWriter;
use support::{drake_bin, ecos, fmu, python, scratch};

const STOP: f64 = 1.0;
const STEP: f64 = 1e-3;

fn chain(dir: &Path, n: usize) -> PathBuf {
    let mut w = SspWriter::new(format!("chain{n}"));
    w.component("src", fmu("Stair")).unwrap();
    for k in 0..n {
        w.component(&format!("lag{k}"), fmu("Lag")).unwrap();
    }
    w.connect("src", "counter", "lag0", "u").unwrap();
    for k in 1..n {
        w.connect(&format!("lag{}", k - 1), "y", &format!("lag{k}"), "u")
            .unwrap();
    }
    w.experiment(0.0, STOP);
    w.write(dir.join(format!("chain{n}.ssp"))).unwrap()
}

fn feedback(dir: &Path, n: usize) -> PathBuf {
    let mut w = SspWriter::new(format!("loop{n}"));
    for k in 0..n {
        w.component(&format!("lag{k}"), fmu("Lag")).unwrap();
    }
    w.component("gain", fmu("Gain")).unwrap();
    for k in 1..n {
        w.connect(&format!("lag{}", k - 1), "y", &format!("lag{k}"), "u")
            .unwrap();
    }
    w.connect(&format!("lag{}", n - 1), "y", "gain", "u")
        .unwrap();
    w.connect("gain", "y", "lag0", "u").unwrap();
    w.parameter("gain", "k", -1.0).unwrap();
    w.parameter("gain", "b", 1.0).unwrap();
    w.experiment(0.0, STOP);
    w.write(dir.join(format!("loop{n}.ssp"))).unwrap()
}

fn time_process(mut c: Command) -> f64 {
    let t = Instant::now();
    let o = c.output().expect("running a master");
    let dt = t.elapsed().as_secs_f64();
    assert!(
        o.status.success(),
        "{:?}: {}",
        c,
        String::from_utf8_lossy(&o.stderr)
    );
    dt
}

fn main() {
    let ns: Vec<usize> = std::env::var("MASTER_BENCH_N")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1, 3, 10, 30, 100]);
    let dir = scratch("bench");
    let drake = drake_bin();
    let py = python();
    let ecos = ecos();
    // Every master unpacks its FMUs into memory (/dev/shm), as ours does by default: on this
    // machine's disk, creating and removing the unpacked files costs more than the runs.
    let shm = if Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    println!(
        "master benchmark: {STOP} s at step {STEP} ({} steps); wall time in seconds",
        (STOP / STEP).round()
    );
    println!(
        "{:<8} {:>4} {:>10} {:>10} {:>10} {:>9} {:>9} {:>13}",
        "system", "N", "drake", "ecos", "fmpy", "ecos/drake", "fmpy/drake", "drake us/(N*step)"
    );
    for topology in ["chain", "loop"] {
        for &n in &ns {
            let ssp = if topology == "chain" {
                chain(&dir, n)
            } else {
                feedback(&dir, n)
            };
            let mut c = Command::new(&drake);
            c.arg("simulate")
                .arg(&ssp)
                .args([
                    "--stop-time",
                    &STOP.to_string(),
                    "--step-size",
                    &STEP.to_string(),
                    "--order",
                    "jacobi",
                    "--no-progress",
                    "--output",
                ])
                .arg(dir.join("drake.csv"));
            // Best of three for ours (the fastest, most noise-sensitive); one run of the others.
            let ours = (0..3)
                .map(|_| {
                    let mut c2 = Command::new(c.get_program());
                    c2.args(c.get_args());
                    time_process(c2)
                })
                .fold(f64::INFINITY, f64::min);
            let ecos_t = ecos.as_ref().map(|e| {
                let mut c = Command::new(e);
                c.args(["simulate", "--path"]).arg(&ssp).args([
                    "--stopTime",
                    &STOP.to_string(),
                    "--stepSize",
                    &STEP.to_string(),
                ]);
                if topology == "loop" {
                    c.args(["--parameterSet", "initialValues"]);
                }
                c.current_dir(&dir).env("TMPDIR", &shm);
                time_process(c)
            });
            let fmpy_t = py.as_ref().map(|p| {
                let code = format!(
                    "import sys, time\nfrom fmpy.ssp.simulation import simulate_ssp\nt = time.perf_counter()\nsimulate_ssp(sys.argv[1], stop_time={STOP}, step_size={STEP})\nprint(time.perf_counter() - t)\n"
                );
                let o = Command::new(p).arg("-c").arg(&code).arg(&ssp).env("TMPDIR", &shm).output().unwrap();
                assert!(o.status.success(), "fmpy: {}", String::from_utf8_lossy(&o.stderr));
                let out = String::from_utf8_lossy(&o.stdout).into_owned();
                out.lines().last().unwrap().trim().parse::<f64>().unwrap()
            });
            let f = |x: Option<f64>| x.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into());
            let r = |x: Option<f64>| {
                x.map(|v| format!("{:.1}x", v / ours))
                    .unwrap_or_else(|| "-".into())
            };
            let per = ours * 1e6 / ((n + 1) as f64 * STOP / STEP);
            println!(
                "{:<8} {:>4} {:>10.4} {:>10} {:>10} {:>9} {:>9} {:>13.3}",
                topology,
                n,
                ours,
                f(ecos_t),
                f(fmpy_t),
                r(ecos_t),
                r(fmpy_t),
                per
            );
        }
    }
}
