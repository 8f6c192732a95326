//! Simulation speed: our framework against a hand-written fixed-size Dormand-Prince loop (the
//! floor of framework overhead) and against pydrake's C++-backed systems (runge_kutta5).
//!
//! `cargo bench -p drake-examples --bench simulate` prints a table. pydrake's numbers come
//! from `benchmarks/python/pydrake_bench.py`, run by this benchmark when `target/pyenv` exists
//! (`scripts/python-env.sh` makes it); otherwise those columns are empty.

#![forbid(unsafe_code)]

use drake_core::{simulate, Integrator, Recording, SimulationOptions, System};
use drake_examples::pendulum::Pendulum;
use drake_examples::SimpleCt;
use std::hint::black_box;
use std::time::Instant;

/// Median wall time of `f` over at least 7 runs and at least 0.3 s.
fn median_time(mut f: impl FnMut()) -> f64 {
    f();
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 7 || start.elapsed().as_secs_f64() < 0.3 {
        let t = Instant::now();
        f();
        times.push(t.elapsed().as_secs_f64());
        if times.len() > 200_000 {
            break;
        }
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    times[times.len() / 2]
}

/// The hand-written loop: Dormand-Prince 5(4) with exactly the framework's step-size control
/// (Hairer's dopri5: initial step, PI controller, FSAL), on fixed-size arrays, no recording.
fn dopri_hand<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    x0: [f64; N],
    tf: f64,
    tol: f64,
) -> ([f64; N], u64) {
    const C: [f64; 5] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0];
    let (a21, a31, a32, a41, a42, a43) = (
        1.0 / 5.0,
        3.0 / 40.0,
        9.0 / 40.0,
        44.0 / 45.0,
        -56.0 / 15.0,
        32.0 / 9.0,
    );
    let (a51, a52, a53, a54) = (
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    );
    let (a61, a62, a63, a64, a65) = (
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    );
    let (a71, a73, a74, a75, a76) = (
        35.0 / 384.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    );
    let (e1, e3, e4, e5, e6, e7) = (
        71.0 / 57600.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    );
    let _ = C;
    let comb = |x: &[f64; N], h: f64, ks: &[(&[f64; N], f64)]| {
        let mut out = *x;
        for i in 0..N {
            let mut s = 0.0;
            for (k, c) in ks {
                s += c * k[i];
            }
            out[i] += h * s;
        }
        out
    };
    let mut x = x0;
    let mut t = 0.0;
    let mut k1 = f(&x);
    // Initial step (hinit).
    let sk = |v: f64| tol + tol * v.abs();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..N {
        dnf += (k1[i] / sk(x[i])).powi(2);
        dny += (x[i] / sk(x[i])).powi(2);
    }
    let mut h: f64 = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    let y1 = comb(&x, h, &[(&k1, 1.0)]);
    let f1 = f(&y1);
    let mut der2 = 0.0;
    for i in 0..N {
        der2 += ((f1[i] - k1[i]) / sk(x[i])).powi(2);
    }
    let der2 = (der2 / N as f64).sqrt() / h;
    let der12 = der2.abs().max((dnf / N as f64).sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(0.2)
    };
    h = (100.0 * h).min(h1);
    let (mut ln_facold, mut rejected, mut steps) = (1e-4f64.ln(), false, 0u64);
    loop {
        let mut last = false;
        let mut hh = h;
        if t + 1.01 * hh >= tf {
            hh = tf - t;
            last = true;
        }
        let k2 = f(&comb(&x, hh, &[(&k1, a21)]));
        let k3 = f(&comb(&x, hh, &[(&k1, a31), (&k2, a32)]));
        let k4 = f(&comb(&x, hh, &[(&k1, a41), (&k2, a42), (&k3, a43)]));
        let k5 = f(&comb(
            &x,
            hh,
            &[(&k1, a51), (&k2, a52), (&k3, a53), (&k4, a54)],
        ));
        let k6 = f(&comb(
            &x,
            hh,
            &[(&k1, a61), (&k2, a62), (&k3, a63), (&k4, a64), (&k5, a65)],
        ));
        let xn = comb(
            &x,
            hh,
            &[(&k1, a71), (&k3, a73), (&k4, a74), (&k5, a75), (&k6, a76)],
        );
        let k7 = f(&xn);
        let mut err = 0.0;
        for i in 0..N {
            let e =
                hh * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
            let s = tol + tol * x[i].abs().max(xn[i].abs());
            err += (e / s).powi(2);
        }
        let err = (err / N as f64).sqrt();
        // The PI controller in logarithms, as core's Dormand-Prince computes it (one ln and
        // one exp per step), so that the ratio measures the simulator's overhead only.
        let ln_err = err.ln();
        if err <= 1.0 {
            let fac = ((0.17 * ln_err - 0.04 * ln_facold).exp() / 0.9).clamp(0.1, 5.0);
            let mut hnew = hh / fac;
            if rejected {
                hnew = hnew.min(hh);
            }
            ln_facold = if err >= 1e-4 { ln_err } else { 1e-4f64.ln() };
            rejected = false;
            steps += 1;
            x = xn;
            k1 = k7;
            t = if last { tf } else { t + hh };
            if last {
                return (x, steps);
            }
            h = hnew;
        } else {
            h = hh / ((0.17 * ln_err).exp() / 0.9).min(5.0);
            rejected = true;
        }
    }
}

struct Row {
    problem: &'static str,
    tol: f64,
    ours_off: f64,
    ours_dense: f64,
    hand: f64,
    steps: u64,
    hand_steps: u64,
    evals: u64,
    error: f64,
}

fn pydrake() -> Vec<serde_json::Value> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let python =
        std::env::var("DRAKE_PYTHON").unwrap_or_else(|_| format!("{root}/target/pyenv/bin/python"));
    if !std::path::Path::new(&python).exists() {
        eprintln!("(no {python}: run scripts/python-env.sh for the pydrake columns)");
        return Vec::new();
    }
    let json = std::env::temp_dir()
        .join("drake_pydrake_bench.json")
        .display()
        .to_string();
    let status = std::process::Command::new(&python)
        .args([
            &format!("{root}/benchmarks/python/pydrake_bench.py"),
            "--json",
            &json,
            "--problems",
            "cubic,pendulum",
            "--max-step",
            "10",
        ])
        .stdout(std::process::Stdio::null())
        .status();
    match status {
        Ok(s) if s.success() => {
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap_or_default())
                .unwrap_or_default()
        }
        _ => {
            eprintln!("(pydrake benchmark failed to run)");
            Vec::new()
        }
    }
}

/// `--only PROBLEM TOL WHICH REPS` (e.g. `--only cubic 1e-4 simulate 1000`): runs one case
/// `REPS` times and prints nothing else, for instruction counts (`valgrind --tool=callgrind`;
/// the difference of two REPS divided by their difference is the cost of one run). `WHICH` is
/// `simulate` (no recording) or `hand`.
fn only(args: &[String]) {
    let [problem, tol, which, reps] = args else {
        panic!("--only PROBLEM TOL WHICH REPS");
    };
    let tol: f64 = tol.parse().expect("TOL");
    let reps: usize = reps.parse().expect("REPS");
    let pend = Pendulum::default();
    let opts = SimulationOptions {
        recording: Recording::Off,
        ..SimulationOptions::with_tolerance(tol)
    };
    let pend_f = |x: &[f64; 2]| {
        let p = Pendulum::default();
        [
            x[1],
            (-p.b * x[1] - p.m * p.g * p.l * x[0].sin()) / (p.m * p.l * p.l),
        ]
    };
    for _ in 0..reps {
        match (problem.as_str(), which.as_str()) {
            ("cubic", "simulate") => {
                black_box(
                    simulate(black_box(&SimpleCt), (0.0, 10.0), Some(&[0.99]), &opts).unwrap(),
                );
            }
            ("cubic", "hand") => {
                black_box(dopri_hand(
                    |x: &[f64; 1]| [-x[0] + x[0] * x[0] * x[0]],
                    black_box([0.99]),
                    10.0,
                    tol,
                ));
            }
            ("pendulum", "simulate") => {
                black_box(
                    simulate(black_box(&pend), (0.0, 10.0), Some(&[1.0, 0.0]), &opts).unwrap(),
                );
            }
            ("pendulum", "hand") => {
                black_box(dopri_hand(pend_f, black_box([1.0, 0.0]), 10.0, tol));
            }
            _ => panic!("unknown case {problem} {which}"),
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--only") {
        only(&args[i + 1..]);
        return;
    }
    let cubic_exact = SimpleCt::exact(0.99, 10.0);
    let pend = Pendulum::default();
    let pend_ref = simulate(
        &pend,
        (0.0, 10.0),
        Some(&[1.0, 0.0]),
        &SimulationOptions {
            integrator: Integrator::Rk4 { h: 1e-4 },
            recording: Recording::Off,
            ..Default::default()
        },
    )
    .unwrap()
    .final_state;
    let pend_f = |x: &[f64; 2]| {
        let p = Pendulum::default();
        [
            x[1],
            (-p.b * x[1] - p.m * p.g * p.l * x[0].sin()) / (p.m * p.l * p.l),
        ]
    };
    let mut rows = Vec::new();
    fn run_with<S: System>(
        sys: &S,
        x0: &[f64],
        tol: f64,
        rec: Recording,
        integrator: Integrator,
    ) -> drake_core::Simulation {
        let opts = SimulationOptions {
            recording: rec,
            integrator,
            ..SimulationOptions::with_tolerance(tol)
        };
        simulate(sys, (0.0, 10.0), Some(x0), &opts).unwrap()
    }
    fn run<S: System>(sys: &S, x0: &[f64], tol: f64, rec: Recording) -> drake_core::Simulation {
        run_with(sys, x0, tol, rec, Integrator::DormandPrince45)
    }
    let tols = [1e-4, 1e-6, 1e-8, 1e-10, 1e-12];
    for &tol in &tols {
        let sim = run(&SimpleCt, &[0.99], tol, Recording::Off);
        let ours_off = median_time(|| {
            black_box(run(black_box(&SimpleCt), &[0.99], tol, Recording::Off));
        });
        let ours_dense = median_time(|| {
            black_box(run(black_box(&SimpleCt), &[0.99], tol, Recording::Dense));
        });
        let (xh, hand_steps) = dopri_hand(
            |x: &[f64; 1]| [-x[0] + x[0] * x[0] * x[0]],
            [0.99],
            10.0,
            tol,
        );
        let hand = median_time(|| {
            black_box(dopri_hand(
                |x: &[f64; 1]| [-x[0] + x[0] * x[0] * x[0]],
                black_box([0.99]),
                10.0,
                tol,
            ));
        });
        assert!(
            (xh[0] - sim.final_state[0]).abs() < 1e-12,
            "hand loop and framework agree"
        );
        rows.push(Row {
            problem: "cubic",
            tol,
            ours_off,
            ours_dense,
            hand,
            steps: sim.stats.steps,
            hand_steps,
            evals: sim.stats.derivative_evaluations,
            error: (sim.final_state[0] - cubic_exact).abs(),
        });
    }
    for &tol in &tols {
        let sim = run(&pend, &[1.0, 0.0], tol, Recording::Off);
        let ours_off = median_time(|| {
            black_box(run(black_box(&pend), &[1.0, 0.0], tol, Recording::Off));
        });
        let ours_dense = median_time(|| {
            black_box(run(black_box(&pend), &[1.0, 0.0], tol, Recording::Dense));
        });
        let (_, hand_steps) = dopri_hand(pend_f, [1.0, 0.0], 10.0, tol);
        let hand = median_time(|| {
            black_box(dopri_hand(pend_f, black_box([1.0, 0.0]), 10.0, tol));
        });
        let error = (sim.final_state[0] - pend_ref[0])
            .abs()
            .max((sim.final_state[1] - pend_ref[1]).abs());
        rows.push(Row {
            problem: "pendulum",
            tol,
            ours_off,
            ours_dense,
            hand,
            steps: sim.stats.steps,
            hand_steps,
            evals: sim.stats.derivative_evaluations,
            error,
        });
    }
    println!("## Framework overhead: simulate() vs a hand-written fixed-size Dormand-Prince loop");
    println!();
    println!("| problem | rtol = atol | steps (hand) | f evals | error at t = 10 | simulate, no recording (us) | simulate, dense recording (us) | hand loop (us) | overhead (no rec.) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:.0e} | {} ({}) | {} | {:.2e} | {:.2} | {:.2} | {:.2} | {:.2}x |",
            r.problem,
            r.tol,
            r.steps,
            r.hand_steps,
            r.evals,
            r.error,
            r.ours_off * 1e6,
            r.ours_dense * 1e6,
            r.hand * 1e6,
            r.ours_off / r.hand
        );
    }
    let py = pydrake();
    if py.is_empty() {
        return;
    }
    println!();
    println!("## Against pydrake (Simulator, runge_kutta5, C++-backed systems), at equal or smaller error");
    println!();
    println!("Ours: the loosest tolerance on a quarter-decade grid whose error at t = 10 is <= pydrake's; timed without recording (as pydrake, which records nothing here) and with dense recording of state and output.");
    println!();
    println!("| problem | pydrake accuracy | pydrake error | pydrake (us) | pydrake steps | our method | our tol | our error | our steps | ours (us) | speed-up | ours, recording (us) | speed-up, recording |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for rec in &py {
        let problem = rec["problem"].as_str().unwrap_or("");
        let (acc, err, secs, steps) = (
            rec["accuracy"].as_f64().unwrap_or(0.0),
            rec["error"].as_f64().unwrap_or(0.0),
            rec["seconds"].as_f64().unwrap_or(0.0),
            rec["steps"].as_u64().unwrap_or(0),
        );
        for (method, integrator) in [
            ("DP45", Integrator::DormandPrince45),
            ("DOP853", Integrator::DormandPrince853),
        ] {
            let sim_of = |tol: f64, rec: Recording| match problem {
                "cubic" => run_with(&SimpleCt, &[0.99], tol, rec, integrator),
                _ => run_with(&pend, &[1.0, 0.0], tol, rec, integrator),
            };
            let error_of = |sim: &drake_core::Simulation| match problem {
                "cubic" => (sim.final_state[0] - cubic_exact).abs(),
                _ => (sim.final_state[0] - pend_ref[0])
                    .abs()
                    .max((sim.final_state[1] - pend_ref[1]).abs()),
            };
            let found = (8..=56)
                .map(|k| 10f64.powf(-k as f64 / 4.0))
                .find_map(|tol| {
                    let sim = sim_of(tol, Recording::Off);
                    let e = error_of(&sim);
                    (e <= err).then_some((tol, e, sim.stats.steps))
                });
            let Some((tol, e, our_steps)) = found else {
                println!("| {problem} | {acc:.0e} | {err:.2e} | {:.1} | {steps} | {method} | - | none of ours reaches it | - | - | - | - | - |", secs * 1e6);
                continue;
            };
            let off = median_time(|| {
                black_box(sim_of(tol, Recording::Off));
            });
            let dense = median_time(|| {
                black_box(sim_of(tol, Recording::Dense));
            });
            println!("| {problem} | {acc:.0e} | {err:.2e} | {:.1} | {steps} | {method} | {tol:.1e} | {e:.2e} | {our_steps} | {:.2} | {:.0}x | {:.2} | {:.0}x |", secs * 1e6, off * 1e6, secs / off, dense * 1e6, secs / dense);
        }
    }
}
