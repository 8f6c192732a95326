//! SSP: files written from Rust (and by `drake compose`) read back into our master, and run
//! in fmpy's `simulate_ssp` and in ecos, with results compared to our master's.

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

use drake_fmu::import::InstanceOptions;
use drake_fmu::master::{LoopSolver, MasterOptions, Order};
use drake_fmu::ssp::{Ssp, SspWriter};
use support::{ecos, fmu, python, run_python, scratch};

fn ours(ssp: &Path, opts: &MasterOptions) -> (Vec<String>, Vec<f64>, Vec<Vec<f64>>) {
    let s = Ssp::open(ssp).unwrap();
    let mut m = s
        .cosimulation(&[], &HashMap::new(), &InstanceOptions::default())
        .unwrap();
    let names = m.signal_names();
    let (mut ts, mut rows) = (Vec::new(), Vec::new());
    m.run(opts, &mut |t, y| {
        ts.push(t);
        rows.push(y.to_vec());
        Ok(())
    })
    .unwrap();
    (names, ts, rows)
}

/// Lag `a` -> Lag `b` (T = 2 by a parameter binding) and Lag `p` <-> Gain `c` (k = -1,
/// b = 1): a chain and a loop in one system.
fn write_system(dir: &Path, bindings: bool) -> std::path::PathBuf {
    let lag = fmu("Lag");
    let gain = fmu("Gain");
    let src = fmu("Stair");
    let mut w = SspWriter::new("chain_and_loop");
    w.component("src", &src).unwrap();
    w.component("a", &lag).unwrap();
    w.component("b", &lag).unwrap();
    w.component("p", &lag).unwrap();
    w.component("c", &gain).unwrap();
    w.connect("src", "counter", "a", "u").unwrap();
    w.connect("a", "y", "b", "u").unwrap();
    w.connect("p", "y", "c", "u").unwrap();
    w.connect("c", "y", "p", "u").unwrap();
    if bindings {
        w.parameter("b", "T", 2.0).unwrap();
        w.parameter("c", "k", -1.0).unwrap();
        w.parameter("c", "b", 1.0).unwrap();
    }
    w.experiment(0.0, 3.0);
    let d = w.description();
    assert!(
        d.check()
            .iter()
            .all(|p| p.severity != drake_xml::Severity::Error),
        "{:?}",
        d.check()
    );
    w.write(dir.join(if bindings { "bound.ssp" } else { "plain.ssp" }))
        .unwrap()
}

#[test]
fn written_ssp_reads_back_with_bindings() {
    let d = scratch("ssp_read");
    let p = write_system(&d, true);
    let s = Ssp::open(&p).unwrap();
    let names: Vec<&str> = s.components().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["src", "a", "b", "p", "c"]);
    // One FMU file, one unpacked copy, shared by a, b and p.
    assert!(std::sync::Arc::ptr_eq(
        &s.components()[1].fmu,
        &s.components()[2].fmu
    ));
    assert_eq!(s.default_experiment(), (Some(0.0), Some(3.0)));
    let (names, ts, rows) = ours(
        &p,
        &MasterOptions {
            stop_time: 3.0,
            step_size: 0.01,
            ..Default::default()
        },
    );
    assert_eq!(names, ["src.counter", "a.y", "b.y", "p.y", "c.y"]);
    // The loop settles at y = 1/2 (der y = 1 - 2y) with the bound gain parameters.
    let last = rows.last().unwrap();
    assert!((ts.last().unwrap() - 3.0).abs() < 1e-12);
    assert!(
        (last[3] - 0.5 * (1.0 - (-6.0f64).exp())).abs() < 0.01,
        "{last:?}"
    );
    // The stair steps at whole seconds (time events inside the CS FMU).
    assert_eq!(rows[50][0], 1.0);
    assert_eq!(rows[150][0], 2.0);
}

#[test]
fn our_ssp_in_fmpy_matches_our_master() {
    let Some(py) = python() else { return };
    let d = scratch("ssp_fmpy");
    let p = write_system(&d, false);
    // fmpy: Jacobi, connectors 0 during the first step, row k labelled with the start time
    // of step k + 1 whose end values it holds.
    let (names, _ts, rows) = ours(
        &p,
        &MasterOptions {
            stop_time: 3.0,
            step_size: 0.01,
            order: Order::Jacobi,
            consistent_outputs: false,
            zero_initial_inputs: true,
            ..Default::default()
        },
    );
    let code = r#"
import sys, json
from fmpy.ssp.simulation import simulate_ssp
r = simulate_ssp(sys.argv[1], stop_time=3, step_size=0.01)
print(json.dumps({n: [float(x) for x in r[n]] for n in r.dtype.names}))
"#;
    let out = run_python(&py, code, &[p.to_str().unwrap()]);
    let line = out.lines().rev().find(|l| l.starts_with('{')).unwrap();
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    let mut compared = 0;
    for (j, name) in names.iter().enumerate() {
        let Some(col) = v.get(name.as_str()).and_then(|c| c.as_array()) else {
            continue;
        };
        let n = col.len().min(rows.len() - 1);
        for k in 0..n {
            let f = col[k].as_f64().unwrap();
            assert!(
                (f - rows[k + 1][j]).abs() < 1e-9,
                "{name} row {k}: fmpy {f} ours {}",
                rows[k + 1][j]
            );
        }
        compared += 1;
    }
    assert!(
        compared >= 4,
        "compared {compared} columns of {names:?}; fmpy has {:?}",
        v.as_object().map(|o| o.keys().collect::<Vec<_>>())
    );
}

#[test]
fn our_ssp_in_ecos_matches_our_master() {
    let Some(ecos) = ecos() else { return };
    let d = scratch("ssp_ecos");
    let p = write_system(&d, true);
    let (names, _ts, rows) = ours(
        &p,
        &MasterOptions {
            stop_time: 3.0,
            step_size: 0.01,
            order: Order::Jacobi,
            consistent_outputs: false,
            ..Default::default()
        },
    );
    let out = Command::new(&ecos)
        .args(["simulate", "--path"])
        .arg(&p)
        .args([
            "--stopTime",
            "3",
            "--stepSize",
            "0.01",
            "--parameterSet",
            "initialValues",
        ])
        .current_dir(&d)
        .env("TMPDIR", &d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ecos: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|e| e == "csv"))
        .expect("ecos wrote no CSV");
    let t = support::Table::read(&csv);
    let times = t.column("time");
    let mut compared = 0;
    for (j, name) in names.iter().enumerate() {
        if name == "c.y" {
            // ecos records a direct-feedthrough output after moving the new values to its
            // inputs; ours (plain Jacobi) records it from the step.
            continue;
        }
        let (c, v) = name.split_once('.').unwrap();
        let col_name = format!("{c}::{v}[REAL]");
        if !t.header.contains(&col_name) {
            continue;
        }
        let col = t.column(&col_name);
        let mut worst: f64 = 0.0;
        for (k, tk) in times.iter().enumerate() {
            let i = (tk / 0.01).round() as usize;
            if i < rows.len() {
                worst = worst.max((col[k] - rows[i][j]).abs());
            }
        }
        // ecos prints 6 decimals.
        assert!(worst <= 1.5e-6, "{name}: ecos vs ours differ by {worst}");
        compared += 1;
    }
    assert!(
        compared >= 4,
        "compared {compared} columns; ecos has {:?}",
        t.header
    );
}

#[test]
fn compose_feedback_with_newton_and_drake_simulate() {
    let d = scratch("compose");
    let p = d.join("fb.ssp");
    let bin = support::drake_bin();
    let o = Command::new(&bin)
        .args(["compose", "feedback"])
        .arg(fmu("Lag"))
        .arg(fmu("Gain"))
        .arg("-o")
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, ts, rows) = ours(
        &p,
        &MasterOptions {
            stop_time: 1.0,
            step_size: 0.1,
            loop_solver: LoopSolver::Newton,
            ..Default::default()
        },
    );
    assert_eq!(names, ["Lag.y", "Gain.y"]);
    assert_eq!(ts.len(), 11);
    // Gain defaults k = 1, b = 0 with Lag: der y = 0 from y = 0.
    assert!(rows.iter().all(|r| r[0].abs() < 1e-12));
    let out = d.join("fb.csv");
    let o = Command::new(&bin)
        .arg("simulate")
        .arg(&p)
        .args([
            "--stop-time",
            "2",
            "--step-size",
            "0.05",
            "--start",
            "Gain.k=-1",
            "--start",
            "Gain.b=1",
            "--loop-solver",
            "newton",
            "--output",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = support::Table::read(&out);
    assert_eq!(t.header, ["time", "Lag.y", "Gain.y"]);
    let y = t.column("Lag.y");
    let exact = 0.5 * (1.0 - (-4.0f64).exp());
    assert!(
        (y[y.len() - 1] - exact).abs() < 0.01,
        "{} vs {exact}",
        y[y.len() - 1]
    );
}
