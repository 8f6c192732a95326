//! Analysis speed against the peers, in one run: linearization of the 7-dof URDF arm
//! (`examples/urdf/Iiwa7.urdf`: ours by Ridders' and by central differences, the plant having
//! no analytic Jacobian, against pydrake's autodiff `FirstOrderTaylorApproximation`), regions
//! of attraction of the cubic and of the reversed Van der Pol oscillator (ours: S-procedure
//! with bisection on clarabel; pydrake's `RegionOfAttraction`: one SOS program on its bundled
//! solver), and Lyapunov equations of 10 to 200 states (ours: Bartels-Stewart on our real
//! Schur form; scipy's `solve_continuous_lyapunov` / `solve_discrete_lyapunov` on LAPACK).
//!
//! `cargo bench -p drake-examples --bench analysis` prints the table;
//! `ANALYSIS_BENCH_ONLY=lyapunov` (or `linearize`, `roa`) runs one part only, both sides.
//! The peers come from
//! `benchmarks/python/analysis_bench.py`, run with `target/pyenv/bin/python` (or
//! `$DRAKE_PYTHON`) and `OPENBLAS_NUM_THREADS=1` (both sides single-threaded); without the
//! venv those columns are empty. Times are medians of repeated calls; ratios are peer time
//! over ours (above 1: ours faster). Each row also checks that both sides agree.

use drake_core::analysis::linearization::{linearize, DerivativeMethod, LinearizeOptions};
use drake_core::analysis::lyapunov::{solve_continuous_lyapunov, solve_discrete_lyapunov};
use drake_core::analysis::roa::{region_of_attraction, RoaOptions};
use drake_core::multibody::RigidBodyPlant;
use drake_examples::{SimpleCt, VanDerPol};
use nalgebra::DMatrix;
use serde_json::Value;
use std::hint::black_box;

const SIZES: [usize; 4] = [10, 50, 100, 200];

#[path = "peer.rs"]
mod peer;
use peer::{fmt_time, matrix, median_time, root};

/// The part named by `ANALYSIS_BENCH_ONLY` (`linearize`, `roa` or `lyapunov`), if any.
fn only() -> Option<String> {
    std::env::var("ANALYSIS_BENCH_ONLY")
        .ok()
        .filter(|s| !s.is_empty())
}

/// Whether the part `what` runs (all of them without `ANALYSIS_BENCH_ONLY`).
fn runs(what: &str) -> bool {
    only().is_none_or(|o| o == what)
}

fn peers() -> Option<Value> {
    let sizes: Vec<String> = SIZES.iter().map(|n| n.to_string()).collect();
    let mut args = vec![
        "--urdf".into(),
        format!("{}/examples/urdf/Iiwa7.urdf", root()),
        "--sizes".into(),
        sizes.join(","),
    ];
    if let Some(o) = only() {
        args.extend(["--only".into(), o]);
    }
    peer::run("analysis_bench.py", &args)
}

fn row(what: &str, ours: f64, theirs: Option<f64>, check: &str) {
    println!(
        "{:<44} {:>11} {:>11} {:>8}   {}",
        what,
        fmt_time(ours),
        theirs.map(fmt_time).unwrap_or_else(|| "-".into()),
        theirs
            .map(|t| format!("{:.2}x", t / ours))
            .unwrap_or_else(|| "-".into()),
        check
    );
}

fn lyapunov_matrices(n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_fn(n, n, |i, j| {
        2.0 * (0.37 * (7 * i + 13 * j + 3) as f64).sin() - if i == j { 0.8 * n as f64 } else { 0.0 }
    });
    let q = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            1.0 + (i % 3) as f64
        } else {
            0.2 / (1.0 + (i as f64 - j as f64).abs())
        }
    });
    (a, q)
}

fn main() {
    if let Some(o) = only() {
        if !["linearize", "roa", "lyapunov"].contains(&o.as_str()) {
            eprintln!("ANALYSIS_BENCH_ONLY={o}: expected linearize, roa or lyapunov");
            std::process::exit(2);
        }
    }
    let py = peers();
    println!(
        "\nAnalysis: median time per call, ours vs peers (pydrake {}, scipy {}; ratio = peer / ours)",
        py.as_ref()
            .and_then(|p| p["drake_version"].as_str())
            .unwrap_or("-"),
        py.as_ref().and_then(|p| p["scipy"].as_str()).unwrap_or("-"),
    );
    println!(
        "{:<44} {:>11} {:>11} {:>8}   check",
        "case", "ours", "peer", "ratio"
    );

    if runs("linearize") {
        linearize_rows(py.as_ref());
    }
    if runs("roa") {
        roa_rows(py.as_ref());
    }
    if runs("lyapunov") {
        lyapunov_rows(py.as_ref());
    }
}

/// Linearization of the arm at the Python script's state and input.
fn linearize_rows(py: Option<&Value>) {
    let plant =
        RigidBodyPlant::from_urdf_file(format!("{}/examples/urdf/Iiwa7.urdf", root())).unwrap();
    let n = plant.num_dofs();
    let mut x: Vec<f64> = (0..n).map(|k| 1.5 * (1.1 * k as f64 + 0.2).sin()).collect();
    x.extend((0..n).map(|k| 2.0 * (0.9 * k as f64).cos()));
    let u: Vec<f64> = (0..drake_core::System::num_inputs(&plant))
        .map(|k| 0.3 * k as f64)
        .collect();
    let pl = py.map(|p| &p["linearize"]);
    let pa = pl.and_then(|l| matrix(&l["A"]));
    for (label, method) in [
        (
            "linearize Iiwa7 (14 x 14, 7 in): Ridders",
            DerivativeMethod::Ridders,
        ),
        (
            "linearize Iiwa7: central differences",
            DerivativeMethod::Central,
        ),
    ] {
        let opts = LinearizeOptions {
            method,
            ..Default::default()
        };
        let lin = linearize(&plant, &x, &u, &opts).unwrap();
        let t = median_time(|| {
            black_box(linearize(black_box(&plant), &x, &u, &opts).unwrap());
        });
        let check = match &pa {
            Some(a) => format!("max |A - A_pydrake| = {:.1e}", (&lin.a - a).amax()),
            None => String::new(),
        };
        row(label, t, pl.and_then(|l| l["seconds"].as_f64()), &check);
    }
}

/// Regions of attraction.
fn roa_rows(py: Option<&Value>) {
    let vdp = VanDerPol::reversed(1.0).system();
    let pr = py.and_then(|p| p["roa"].as_array().cloned());
    let cases: [(&str, &dyn drake_core::System, Vec<f64>); 2] = [
        ("region of attraction: cubic", &SimpleCt, vec![0.0]),
        (
            "region of attraction: reversed Van der Pol",
            &vdp,
            vec![0.0, 0.0],
        ),
    ];
    for (k, (label, sys, x0)) in cases.iter().enumerate() {
        let opts = RoaOptions::default();
        let roa = region_of_attraction(*sys, x0, &[], &opts).unwrap();
        let t = median_time(|| {
            black_box(region_of_attraction(*sys, x0, &[], &opts).unwrap());
        });
        let peer = pr.as_ref().map(|r| &r[k]);
        let check = match peer {
            Some(p) => {
                let probe: Vec<f64> = p["probe"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter_map(|v| v.as_f64())
                    .collect();
                let level = roa.value(&probe) / p["v_at_probe"].as_f64().unwrap_or(f64::NAN);
                format!(
                    "level {:.6} vs pydrake {:.6} ({} SDPs)",
                    roa.level, level, roa.sdp_solves
                )
            }
            None => format!("level {:.6} ({} SDPs)", roa.level, roa.sdp_solves),
        };
        row(label, t, peer.and_then(|p| p["seconds"].as_f64()), &check);
    }
}

/// Lyapunov equations.
fn lyapunov_rows(py: Option<&Value>) {
    let pl = py.and_then(|p| p["lyapunov"].as_array().cloned());
    for (k, &n) in SIZES.iter().enumerate() {
        let (a, q) = lyapunov_matrices(n);
        let ad = &a / (2.0 * a.norm());
        let peer = pl.as_ref().map(|l| &l[k]);
        let xc = solve_continuous_lyapunov(&a, &q).unwrap();
        let tc = median_time(|| {
            black_box(solve_continuous_lyapunov(black_box(&a), &q).unwrap());
        });
        let check = |x: &DMatrix<f64>, key: &str| match peer.and_then(|p| p[key].as_f64()) {
            Some(tr) => format!(
                "|trace - scipy's| / trace = {:.1e}",
                (x.trace() - tr).abs() / tr
            ),
            None => String::new(),
        };
        row(
            &format!("continuous Lyapunov, n = {n}"),
            tc,
            peer.and_then(|p| p["continuous_s"].as_f64()),
            &check(&xc, "continuous_trace"),
        );
        let xd = solve_discrete_lyapunov(&ad, &q).unwrap();
        let td = median_time(|| {
            black_box(solve_discrete_lyapunov(black_box(&ad), &q).unwrap());
        });
        row(
            &format!("discrete Lyapunov, n = {n}"),
            td,
            peer.and_then(|p| p["discrete_s"].as_f64()),
            &check(&xd, "discrete_trace"),
        );
    }
}
