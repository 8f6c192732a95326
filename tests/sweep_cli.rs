//! `drake sweep` on the examples' runtime FMUs: every run equals `drake simulate` of the same
//! parameters, the table is the same for any `--jobs`, a failed run keeps its row and the
//! others, bad names fail before any run, a Monte Carlo of LinearGaussian over per-run
//! seeds has the analytic mean and variance, and the runs on reset instances (the default)
//! equal bit for bit those on a new instance each (`--fresh-instances`; `Model::reprepare`
//! against `Model::prepare`, FMI 2.0 and 3.0).

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use std::path::{Path, PathBuf};

use support::{scratch, Table};

use support::{drake_output as drake, output_text as text, path_str as s};

/// The example `model` exported by `drake export` into `dir`.
fn example(dir: &Path, model: &str) -> PathBuf {
    let o = drake(&["export", model, "--out-dir", s(dir)]);
    assert!(o.status.success(), "{}", text(&o));
    dir.join(format!("{model}.fmu"))
}

/// The example `model` exported as FMI 3.0 into `dir`.
fn example3(dir: &Path, model: &str) -> PathBuf {
    let o = drake(&["export", model, "--fmi-version", "3", "--out-dir", s(dir)]);
    assert!(o.status.success(), "{}", text(&o));
    dir.join(format!("{model}.fmu"))
}

/// A sweep's CSV: the header and the rows as text (numbers compared as written, which is
/// Rust's shortest round-trip form).
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let split = |l: &str| -> Vec<String> {
        l.split(',')
            .map(|c| c.trim_matches('"').to_string())
            .collect()
    };
    let header = split(lines.next().unwrap());
    (header, lines.map(split).collect())
}

#[test]
fn a_sweep_equals_drake_simulate_run_by_run_for_any_number_of_jobs() {
    let d = scratch("sweep_jobs");
    for (model, grid, outputs, n, lo, hi) in [
        ("BouncingBall", "cor=0.5:0.9:9", "q,qdot", 9, 0.5, 0.9),
        ("Pendulum", "b=0:1:6", "theta,thetadot", 6, 0.0, 1.0),
    ] {
        let fmu = example(&d, model);
        let mut tables = Vec::new();
        for jobs in ["1", "2"] {
            let out = d.join(format!("{model}-{jobs}.csv"));
            let o = drake(&[
                "sweep",
                s(&fmu),
                "--grid",
                grid,
                "--outputs",
                outputs,
                "--stop-time",
                "3",
                "--jobs",
                jobs,
                "--no-progress",
                "-o",
                s(&out),
            ]);
            assert!(o.status.success(), "{}", text(&o));
            tables.push(rows(&out));
        }
        assert_eq!(
            tables[0], tables[1],
            "{model}: --jobs 1 and --jobs 2 differ"
        );
        let (header, body) = &tables[0];
        let name = grid.split('=').next().unwrap();
        let outs: Vec<&str> = outputs.split(',').collect();
        assert_eq!(header[..2], ["run".to_string(), name.to_string()]);
        assert_eq!(body.len(), n);
        // The grid: evenly spaced, both ends included.
        let first: f64 = body[0][1].parse().unwrap();
        let last: f64 = body.last().unwrap()[1].parse().unwrap();
        assert_eq!((first, last), (lo, hi));
        for row in body {
            assert_eq!(row.last().unwrap(), "", "run {} failed", row[0]);
            let csv = d.join(format!("{model}-one.csv"));
            let o = drake(&[
                "simulate",
                s(&fmu),
                "--stop-time",
                "3",
                "--start",
                &format!("{name}={}", row[1]),
                "-o",
                s(&csv),
            ]);
            assert!(o.status.success(), "{}", text(&o));
            let t = Table::read(&csv);
            for (k, out) in outs.iter().enumerate() {
                let want = *t.column(out).last().unwrap();
                let got: f64 = row[2 + k].parse().unwrap();
                // The same run: the same bits (the CLI's %.16g keeps 16 digits).
                assert!(
                    (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                    "{model} {row:?}: {out} {got} vs {want}"
                );
            }
        }
    }
    // The coefficient of restitution matters: a livelier ball is higher at t = 3.
    let (_, bb) = &rows(&d.join("BouncingBall-1.csv"));
    let q: Vec<f64> = bb.iter().map(|r| r[2].parse().unwrap()).collect();
    assert!(q.windows(2).any(|w| w[0] != w[1]), "{q:?}");
}

#[test]
fn a_failed_run_keeps_its_parameters_and_the_others_their_results() {
    let d = scratch("sweep_fail");
    let fmu = example(&d, "Pendulum");
    let out = d.join("l.csv");
    // l = 0 divides by zero: that run fails, the two others go on.
    let o = drake(&[
        "sweep",
        s(&fmu),
        "--grid",
        "l=-1:1:3",
        "--stop-time",
        "1",
        "--no-progress",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("run 1 (l=0) failed"), "{}", text(&o));
    assert!(text(&o).contains("1 failed"), "{}", text(&o));
    let (header, body) = rows(&out);
    assert_eq!(header, ["run", "l", "theta", "thetadot", "error"]);
    assert_eq!(body[1][2], "NaN");
    assert!(
        body[1].last().unwrap().contains("not finite"),
        "{:?}",
        body[1]
    );
    for r in [&body[0], &body[2]] {
        assert_eq!(r.last().unwrap(), "");
        assert!(r[2].parse::<f64>().unwrap().is_finite());
    }
}

#[test]
fn bad_names_and_malformed_sweeps_fail_before_any_run_with_the_text() {
    let d = scratch("sweep_bad");
    let fmu = example(&d, "BouncingBall");
    let out = d.join("bad.csv");
    for (args, message) in [
        (
            vec!["--grid", "corr=0:1:3"],
            "variable 'corr': no such variable",
        ),
        (
            vec!["--grid", "cor=0:1"],
            "--grid 'cor=0:1': expected NAME=LO:HI:N",
        ),
        (
            vec!["--sample", "cor=beta(1,2)"],
            "unknown distribution 'beta'",
        ),
        (
            vec!["--grid", "cor=0:1:3", "--outputs", "height"],
            "--outputs 'height'",
        ),
        (
            vec!["--grid", "cor=0:1:3", "--reduce", "median"],
            "expected final, max, min or mean",
        ),
    ] {
        let mut a = vec!["sweep", s(&fmu), "-o", s(&out), "--no-progress"];
        a.extend(args);
        let o = drake(&a);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(message), "{a:?}: {}", text(&o));
        assert!(!out.exists(), "{a:?} wrote a table");
    }
    let o = drake(&["sweep", s(&d.join("missing.fmu")), "--grid", "cor=0:1:3"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("missing.fmu"), "{}", text(&o));
}

/// LinearGaussian `xdot = -x + w` from x = 0 with a fresh model seed per run: x(T) at a noise
/// sample instant is Gaussian with mean 0 and variance `V (1 - exp(-2 T))`,
/// `V = tanh(tau/2)/tau` (drake_examples::linear_gaussian). For N runs the sample mean has
/// standard deviation `sigma / sqrt(N)` and the sample variance `sigma^2 sqrt(2 / (N - 1))`;
/// both must be within 5 of those (a false alarm below 1e-6). The seeds come from (seed, run),
/// so the table is the same for 1 and 2 jobs.
#[test]
fn a_monte_carlo_of_linear_gaussian_has_the_analytic_mean_and_variance() {
    let d = scratch("sweep_mc");
    let fmu = example(&d, "LinearGaussian");
    let n = 1000usize;
    let mut tables = Vec::new();
    for jobs in ["1", "2"] {
        let out = d.join(format!("mc{jobs}.csv"));
        let o = drake(&[
            "sweep",
            s(&fmu),
            "--seed-parameter",
            "seed",
            "--samples",
            &n.to_string(),
            "--seed",
            "11",
            "--stop-time",
            "2",
            "--jobs",
            jobs,
            "--no-progress",
            "-o",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        tables.push(rows(&out));
    }
    assert_eq!(tables[0], tables[1]);
    let (header, body) = &tables[0];
    assert_eq!(header, &["run", "seed", "y", "error"]);
    let seeds: std::collections::HashSet<&String> = body.iter().map(|r| &r[1]).collect();
    assert_eq!(seeds.len(), n, "seeds repeat");
    let y: Vec<f64> = body.iter().map(|r| r[2].parse().unwrap()).collect();
    let nf = n as f64;
    let mean = y.iter().sum::<f64>() / nf;
    let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0);
    let tau = drake_examples::linear_gaussian::TAU;
    let sigma2 = drake_examples::linear_gaussian::variance_at_sample(tau, 200);
    assert!(
        mean.abs() < 5.0 * (sigma2 / nf).sqrt(),
        "mean {mean}, sigma^2 {sigma2}"
    );
    let bound = 5.0 * sigma2 * (2.0 / (nf - 1.0)).sqrt();
    assert!(
        (var - sigma2).abs() < bound,
        "variance {var} vs {sigma2} +- {bound}"
    );
}

/// Each job resets its instance between runs (the default) or makes a new one per run
/// (`--fresh-instances`): the tables are equal as text, and the CSV's numbers are in their
/// shortest round-trip form, so every number is the same bit for bit. The sweeps: the
/// bouncing ball's coefficient of restitution, the pendulum's damping, and pendulum lengths
/// where a run in the middle fails (l = 0 divides by zero) and the runs after it, on the same
/// job, must not see its instance. At 1 and 2 jobs.
#[test]
fn runs_on_reset_instances_equal_runs_on_new_instances_bit_for_bit() {
    let d = scratch("sweep_reuse");
    let bb = example(&d, "BouncingBall");
    let pendulum = example(&d, "Pendulum");
    for (fmu, grid, stop, failed) in [
        (&bb, "cor=0.5:0.9:25", "3", None),
        (&pendulum, "b=0:1:12", "3", None),
        (&pendulum, "l=-1:1:9", "1", Some(4)),
    ] {
        let mut tables = Vec::new();
        for jobs in ["1", "2"] {
            for fresh in [false, true] {
                let out = d.join(format!("reuse-{jobs}-{fresh}.csv"));
                let mut a = vec![
                    "sweep",
                    s(fmu),
                    "--grid",
                    grid,
                    "--stop-time",
                    stop,
                    "--jobs",
                    jobs,
                    "--no-progress",
                    "-o",
                    s(&out),
                ];
                if fresh {
                    a.push("--fresh-instances");
                }
                let o = drake(&a);
                assert!(o.status.success(), "{a:?}: {}", text(&o));
                tables.push((jobs, fresh, rows(&out)));
            }
        }
        let (_, _, (header, body)) = &tables[0];
        for (jobs, fresh, t) in &tables[1..] {
            assert_eq!(
                t.1.len(),
                body.len(),
                "{grid}: --jobs {jobs}, fresh {fresh}"
            );
            for (a, b) in body.iter().zip(&t.1) {
                assert_eq!(
                    a, b,
                    "{grid}: reused (--jobs 1) vs --jobs {jobs}, fresh {fresh}"
                );
            }
            assert_eq!(&t.0, header);
        }
        for row in body {
            let run: usize = row[0].parse().unwrap();
            let error = row.last().unwrap();
            if Some(run) == failed {
                assert!(error.contains("not finite"), "{grid}: {row:?}");
            } else {
                assert_eq!(error, "", "{grid}: run {run} failed");
                assert!(row[2].parse::<f64>().unwrap().is_finite(), "{row:?}");
            }
        }
        // The runs differ (a sweep of one repeated run would prove nothing).
        let first: Vec<&String> = body.iter().map(|r| &r[2]).collect();
        assert!(first.windows(2).any(|w| w[0] != w[1]), "{grid}: {first:?}");
    }
}

/// `Model::reprepare` resets the Co-Simulation instance of an earlier run (FMI 2.0's
/// `fmi2Reset` and FMI 3.0's `fmi3Reset`) for other start values: it says it did, and every
/// recorded row (time and outputs) equals bit for bit that of a new instance prepared for the
/// same values. Settings that differ in more than start values, and a Model Exchange run, are
/// refused (`Ok(false)`).
#[test]
fn reprepare_resets_the_instance_and_gives_the_new_instance_results() {
    use drake_fmu::import::{Interface, StartValue};
    use drake_fmu::simulation::{Model, Prepared, Settings};

    fn rows(p: &mut Prepared) -> Vec<Vec<u64>> {
        let mut out = Vec::new();
        p.master
            .run(&p.options, &mut |t, y| {
                out.push(
                    std::iter::once(t)
                        .chain(y.iter().copied())
                        .map(f64::to_bits)
                        .collect(),
                );
                Ok(())
            })
            .unwrap();
        out
    }
    let d = scratch("sweep_reprepare");
    let d3 = d.join("fmi3");
    std::fs::create_dir_all(&d3).unwrap();
    let settings = |name: &str, v: f64| Settings {
        stop_time: Some(3.0),
        start_values: vec![(name.to_string(), StartValue::Number(v))],
        ..Settings::default()
    };
    for (fmu, name, values) in [
        (example(&d, "BouncingBall"), "cor", [0.5, 0.9, 0.7]),
        (example(&d, "Pendulum"), "b", [0.0, 1.0, 0.3]),
        (example3(&d3, "BouncingBall"), "cor", [0.5, 0.9, 0.7]),
    ] {
        let model = Model::open(&fmu).unwrap();
        let mut reused = model.prepare(&settings(name, values[0])).unwrap();
        let first = rows(&mut reused);
        for &v in &values[1..] {
            let s = settings(name, v);
            assert!(
                model.reprepare(&mut reused, &s).unwrap(),
                "{}: not reset",
                fmu.display()
            );
            let got = rows(&mut reused);
            let want = rows(&mut model.prepare(&s).unwrap());
            assert_eq!(got.len(), want.len());
            for (k, (a, b)) in got.iter().zip(&want).enumerate() {
                assert_eq!(a, b, "{} {name}={v}: row {k}", fmu.display());
            }
            assert_ne!(got, first, "{name}={v} gave the results of the first run");
        }
        // Other times: not reusable.
        let other = Settings {
            stop_time: Some(2.0),
            ..settings(name, 0.6)
        };
        assert!(!model.reprepare(&mut reused, &other).unwrap());
        // A Model Exchange run is not reset in place.
        let me = Settings {
            interface: Some(Interface::ModelExchange),
            ..settings(name, 0.6)
        };
        let mut p = model.prepare(&me).unwrap();
        rows(&mut p);
        assert!(!model.reprepare(&mut p, &me).unwrap());
    }
}
