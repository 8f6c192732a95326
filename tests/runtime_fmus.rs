//! FMUs from data through the prebuilt runtimes (`drake export` without a compiler): a URDF
//! plant, a linear model, a polynomial model and an SSP composition, each validated by fmpy
//! and simulated in fmpy (Co-Simulation and Model Exchange) and ecos against an independent
//! reference; and the errors malformed files give.
//!
//! Tolerances follow from the requested accuracy `tol` as in `fmu_masters.rs`: Co-Simulation
//! runs the core simulator (global error within `100 tol` of the exact solution), fmpy's
//! CVode with `rtol = tol` accumulates within `1000 tol` on these problems (local errors of
//! a few hundred steps, sensitivities of order one to ten), and ecos prints 6 decimals.

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use drake_core::multibody::RigidBodyPlant;
use drake_core::polynomial::{Polynomial, PolynomialSystem};
use drake_core::{simulate, Frame, SimulationOptions, System};
use support::{drake, drake_bin, ecos, export, python, run_python, scratch};

const TOL: f64 = 1e-8;

/// fmpy's error bounds per interface, in units of the tolerance (see the module docs).
const KINDS: [(&str, f64); 2] = [("CoSimulation", 100.0), ("ModelExchange", 1000.0)];

fn root() -> PathBuf {
    support::workspace()
}

/// Runs `tests/python/fmpy_run.py args` and returns its output (JSON).
fn fmpy_run(py: &Path, args: &[&str]) -> serde_json::Value {
    let o = Command::new(py)
        .arg(root().join("tests/python/fmpy_run.py"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "fmpy_run.py {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// fmpy validates the FMU without problems.
fn assert_valid(py: &Path, fmu: &Path) {
    let v = fmpy_run(py, &["validate", fmu.to_str().unwrap()]);
    let problems = v[fmu.to_str().unwrap()].as_array().unwrap();
    assert!(problems.is_empty(), "{}: {problems:?}", fmu.display());
}

/// fmpy's rows (all recorded, events too) and column names.
fn fmpy(
    py: &Path,
    fmu: &Path,
    kind: &str,
    stop: f64,
    interval: f64,
    starts: &[String],
) -> (Vec<String>, Vec<Vec<f64>>) {
    let (stop, interval, rtol) = (stop.to_string(), interval.to_string(), TOL.to_string());
    let mut args = vec![
        "simulate",
        fmu.to_str().unwrap(),
        "--type",
        kind,
        "--stop",
        &stop,
        "--interval",
        &interval,
        "--rtol",
        &rtol,
    ];
    for s in starts {
        args.extend(["--start", s.as_str()]);
    }
    let v = fmpy_run(py, &args);
    let names = v["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    let rows = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    (names, rows)
}

/// ecos's CSV (6 decimals) of the FMU at fixed steps.
fn ecos_run(fmu: &Path, dir: &Path, stop: f64, step: f64) -> (Vec<String>, Vec<Vec<f64>>) {
    let bin = ecos().expect("ecos (run scripts/python-env.sh)");
    let d = dir.join(format!(
        "ecos-{}",
        fmu.file_stem().unwrap().to_string_lossy()
    ));
    std::fs::create_dir_all(&d).unwrap();
    let o = Command::new(bin)
        .current_dir(&d)
        .env("TMPDIR", &d)
        .args(["simulate", "--path", fmu.to_str().unwrap()])
        .args([
            "--stopTime",
            &stop.to_string(),
            "--stepSize",
            &step.to_string(),
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "ecos: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stem = fmu.file_stem().unwrap().to_string_lossy().into_owned();
    let t = support::Table::read(&d.join(format!("{stem}.csv")));
    (t.header, t.rows)
}

fn col(names: &[String], name: &str) -> usize {
    names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column '{name}' in {names:?}"))
}

/// Every row of fmpy (CS and ME) and ecos agrees with `reference(t)` on the outputs
/// `outputs` (column names), within the interface's bound.
fn compare(
    py: &Path,
    fmu: &Path,
    dir: &Path,
    outputs: &[&str],
    starts: &[String],
    stop: f64,
    reference: &dyn Fn(f64) -> Vec<f64>,
) {
    for (kind, k) in KINDS {
        let (names, rows) = fmpy(py, fmu, kind, stop, 0.1, starts);
        assert!(
            rows.len() >= (stop / 0.1) as usize,
            "{kind}: {} rows",
            rows.len()
        );
        for r in &rows {
            let want = reference(r[0]);
            for (i, o) in outputs.iter().enumerate() {
                let got = r[col(&names, o)];
                let bound = k * TOL * want[i].abs().max(1.0);
                assert!(
                    (got - want[i]).abs() <= bound,
                    "{} {kind}: {o}({}) = {got} vs {} (bound {bound:e})",
                    fmu.display(),
                    r[0],
                    want[i]
                );
            }
        }
    }
    if starts.is_empty() {
        let (names, rows) = ecos_run(fmu, dir, stop, 0.01);
        assert!(rows.len() > 10, "ecos: {} rows", rows.len());
        let ti = col(&names, "time");
        for r in &rows {
            let want = reference(r[ti]);
            for (i, o) in outputs.iter().enumerate() {
                let got = r[col(&names, &format!("instance::{o}[REAL]"))];
                let bound = 100.0 * TOL * want[i].abs().max(1.0) + 5e-7;
                assert!(
                    (got - want[i]).abs() <= bound,
                    "{} ecos: {o}({}) = {got} vs {}",
                    fmu.display(),
                    r[ti],
                    want[i]
                );
            }
        }
    }
}

/// `drake export robot.urdf`: the acrobot and the cart-pole (outputs chosen) against the
/// native RigidBodyPlant from a swinging start.
#[test]
fn urdf_plants_match_the_native_rigid_body_plant() {
    let Some(py) = python() else { return };
    let dir = scratch("runtime-urdf");
    for (file, extra, outputs) in [
        (
            "Acrobot",
            vec![],
            vec!["shoulder", "elbow", "shoulder_dot", "elbow_dot"],
        ),
        ("CartPole", vec!["--outputs", "x,theta"], vec!["x", "theta"]),
    ] {
        let urdf = root().join(format!("examples/urdf/{file}.urdf"));
        let mut args = vec![urdf.to_str().unwrap()];
        args.extend(extra.iter().copied());
        eprintln!("[runtime_fmus] drake export {}", args.join(" "));
        let fmu = export(&dir, &args);
        assert_valid(&py, &fmu);
        let plant = RigidBodyPlant::from_urdf_file(&urdf).unwrap();
        let x0 = [0.4, 0.3, 0.0, 0.0];
        let coords = plant.state_frame().coordinates().to_vec();
        let starts: Vec<String> = coords
            .iter()
            .zip(x0)
            // A state named like an output is exported as `state.<name>`.
            .map(|(c, v)| match outputs.contains(&c.as_str()) {
                true => format!("state.{c}={v}"),
                false => format!("{c}={v}"),
            })
            .collect();
        let native = simulate(
            &plant,
            (0.0, 2.0),
            Some(&x0),
            &SimulationOptions::with_tolerance(TOL),
        )
        .unwrap();
        let idx: Vec<usize> = outputs
            .iter()
            .map(|o| coords.iter().position(|c| c == o).unwrap())
            .collect();
        let reference = |t: f64| {
            let y = native.output.eval(t);
            idx.iter().map(|&i| y[i]).collect()
        };
        compare(&py, &fmu, &dir, &outputs, &starts, 2.0, &reference);
        // ecos from the URDF's rest state: it stays at rest exactly.
        let (names, rows) = ecos_run(&fmu, &dir, 1.0, 0.01);
        for r in &rows {
            for o in &outputs {
                let c = col(&names, &format!("instance::{o}[REAL]"));
                assert!(r[c].abs() < 1e-9, "{file} ecos moved at rest: {r:?}");
            }
        }
    }
}

/// `drake export --linear`: the mass-spring-damper of examples/models against the exact
/// solution `y = C expm(A t) x0` (scipy); a discrete model against its exact iterates.
#[test]
fn linear_models_match_the_matrix_exponential() {
    let Some(py) = python() else { return };
    let dir = scratch("runtime-linear");
    let file = root().join("examples/models/MassSpringDamper.toml");
    eprintln!("[runtime_fmus] drake export --linear {}", file.display());
    let fmu = export(&dir, &["--linear", file.to_str().unwrap()]);
    assert_valid(&py, &fmu);
    // y(t) on a 0.01 grid from scipy's expm.
    let out = run_python(
        &py,
        "import numpy as np, scipy.linalg as sl\n\
         A = np.array([[0.0, 1.0], [-4.0, -0.4]]); x0 = np.array([1.0, 0.0])\n\
         print(' '.join(repr(float((sl.expm(A * k / 100.0) @ x0)[0])) for k in range(301)))",
        &[],
    );
    let exact: Vec<f64> = out.split_whitespace().map(|v| v.parse().unwrap()).collect();
    let reference = |t: f64| {
        let k = (t * 100.0).round() as usize;
        assert!((t * 100.0 - k as f64).abs() < 1e-6, "off-grid time {t}");
        vec![exact[k]]
    };
    compare(&py, &fmu, &dir, &["position_out"], &[], 3.0, &reference);

    // Discrete: x[n+1] = 0.5 x[n] + u, y = x, T = 0.1: y(n T) = 0.5^n exactly.
    let d = dir.join("Halving.json");
    std::fs::write(
        &d,
        r#"{"A": [[0.5]], "B": [[1.0]], "sample_time": 0.1, "x0": [1.0], "outputs": ["y"]}"#,
    )
    .unwrap();
    let fmu = export(&dir, &["--linear", d.to_str().unwrap()]);
    assert_valid(&py, &fmu);
    for (kind, _) in KINDS {
        let (names, rows) = fmpy(&py, &fmu, kind, 1.0, 0.1, &[]);
        let c = col(&names, "y");
        // The last row at each time holds the value after that instant's update.
        for r in &rows {
            let n = (r[0] / 0.1 + 1e-9).floor() as i32;
            let after = 0.5f64.powi(n + 1);
            let before = 0.5f64.powi(n);
            assert!(
                r[c] == after || r[c] == before,
                "{kind}: y({}) = {}",
                r[0],
                r[c]
            );
        }
        let last = rows.last().unwrap();
        assert!((last[0] - 1.0).abs() < 1e-12);
    }
}

/// `drake export --polynomial`: the Van der Pol file of examples/models against the same
/// polynomials built in Rust and simulated natively.
#[test]
fn polynomial_model_matches_the_native_polynomial_system() {
    let Some(py) = python() else { return };
    let dir = scratch("runtime-polynomial");
    let file = root().join("examples/models/VanDerPol.json");
    eprintln!(
        "[runtime_fmus] drake export --polynomial {}",
        file.display()
    );
    let fmu = export(&dir, &["--polynomial", file.to_str().unwrap()]);
    assert_valid(&py, &fmu);
    let (x, u, _t) = PolynomialSystem::variables(2, 1);
    let mu = 0.5;
    // xdot = v, vdot = -x + mu (1 - x^2) v + u, written with the polynomial operators.
    let one = Polynomial::constant(4, 1.0);
    let f1 = &(&(&(&one - &x[0].pow(2)) * &x[1]).scale(mu) - &x[0]) + &u[0];
    let native = PolynomialSystem::continuous(
        "VanDerPol",
        2,
        1,
        vec![x[1].clone(), f1],
        vec![x[0].clone()],
    )
    .unwrap()
    .with_frames(
        Frame::new("u", ["u".to_string()]),
        Frame::new("x", ["x".to_string(), "v".to_string()]),
        Frame::new("y", ["position".to_string()]),
    )
    .unwrap();
    let sim = simulate(
        &native,
        (0.0, 3.0),
        Some(&[2.0, 0.0]),
        &SimulationOptions::with_tolerance(TOL),
    )
    .unwrap();
    compare(&py, &fmu, &dir, &["position"], &[], 3.0, &|t| {
        sim.output.eval(t)
    });
}

/// `drake export composition.ssp`: a cascade of two runtime FMUs as one FMU gives the SSP's
/// result in our master (the same algorithm: to rounding) and in fmpy's simulate_ssp; the
/// composite FMU passes fmpy's validation and runs in fmpy (CS and ME).
#[test]
fn composite_fmu_matches_the_ssp_in_our_master_and_in_fmpy() {
    let Some(py) = python() else { return };
    let dir = scratch("runtime-composite");
    // fmpy's simulate_ssp wants every input connected: a source without inputs; it starts
    // with its output at 0 (simulate_ssp feeds 0 during the first step, where our master
    // feeds the initial output).
    let osc_file = dir.join("Osc.toml");
    std::fs::write(
        &osc_file,
        "A = [[0.0, 1.0], [-4.0, -0.4]]\nC = [[1.0, 0.0]]\nx0 = [0.0, 1.0]\noutputs = [\"p\"]\n",
    )
    .unwrap();
    let osc = export(&dir, &["--linear", osc_file.to_str().unwrap()]);
    let lag_file = dir.join("Lag.toml");
    std::fs::write(
        &lag_file,
        "A = [[-2.0]]\nB = [[2.0]]\ninputs = [\"u\"]\nstates = [\"x\"]\noutputs = [\"y\"]\n",
    )
    .unwrap();
    let lag = export(&dir, &["--linear", lag_file.to_str().unwrap()]);
    let ssp = dir.join("osc_lag.ssp");
    let (ok, _, err) = drake(&[
        "compose",
        "cascade",
        osc.to_str().unwrap(),
        lag.to_str().unwrap(),
        "-o",
        ssp.to_str().unwrap(),
        "--stop-time",
        "2",
    ]);
    assert!(ok, "{err}");
    eprintln!(
        "[runtime_fmus] drake export {} --order jacobi",
        ssp.display()
    );
    let fmu = export(
        &dir,
        &[
            ssp.to_str().unwrap(),
            "--step-size",
            "0.01",
            "--order",
            "jacobi",
        ],
    );
    assert_valid(&py, &fmu);
    // Our master on the SSP.
    let csv = dir.join("ours.csv");
    let (ok, _, err) = drake(&[
        "simulate",
        ssp.to_str().unwrap(),
        "--stop-time",
        "2",
        "--step-size",
        "0.01",
        "--order",
        "jacobi",
        "--output",
        csv.to_str().unwrap(),
        "--no-progress",
    ]);
    assert!(ok, "{err}");
    let ours = support::Table::read(&csv);
    let oy = ours.column("Lag.y");
    assert_eq!(oy.len(), 201);
    // The composite FMU in fmpy, as Co-Simulation at the SSP's step and as Model Exchange
    // (a sampled model: its time events are the inner communication points).
    for kind in ["CoSimulation", "ModelExchange"] {
        let v = fmpy_run(
            &py,
            &[
                "simulate",
                fmu.to_str().unwrap(),
                "--type",
                kind,
                "--stop",
                "2",
                "--interval",
                "0.01",
            ],
        );
        let names: Vec<String> = v["names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect();
        let c = col(&names, "Lag.y");
        // Last row per time (ME records events).
        let mut rows: Vec<Vec<f64>> = Vec::new();
        for r in v["rows"].as_array().unwrap() {
            let r: Vec<f64> = r
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            match rows.last_mut() {
                Some(p) if (p[0] - r[0]).abs() < 1e-12 => *p = r,
                _ => rows.push(r),
            }
        }
        assert_eq!(rows.len(), 201, "{kind}");
        for (k, r) in rows.iter().enumerate() {
            assert!((r[0] - ours.rows[k][0]).abs() < 1e-9);
            assert!(
                (r[c] - oy[k]).abs() <= 1e-12 * oy[k].abs().max(1.0),
                "{kind}: Lag.y({}) = {} vs our master's {}",
                r[0],
                r[c],
                oy[k]
            );
        }
    }
    // fmpy's simulate_ssp on the same SSP (Jacobi; it labels a row with the start of the
    // step whose end values it holds, so its row k is our row k + 1).
    let code = r#"
import sys
from fmpy.ssp.simulation import simulate_ssp
r = simulate_ssp(sys.argv[1], stop_time=2, step_size=0.01)
print(' '.join(repr(float(x)) for x in r['Lag.y']))
"#;
    let out = run_python(&py, code, &[ssp.to_str().unwrap()]);
    let fy: Vec<f64> = out
        .lines()
        .last()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let n = fy.len().min(oy.len() - 1);
    assert!(n > 150, "{n} rows");
    let e = (0..n)
        .map(|k| (fy[k] - oy[k + 1]).abs())
        .fold(0.0, f64::max);
    assert!(e < 1e-9, "composite vs fmpy simulate_ssp differ by {e}");

    // The same plain interconnection of Model Exchange FMUs as one continuous FMU: its three
    // states integrated by fmpy's CVode (ME) or our simulator (CS), and ecos, against the
    // exact cascade (oscillator into lag: one LTI system).
    eprintln!(
        "[runtime_fmus] drake export {} --model-exchange",
        ssp.display()
    );
    let me = export(
        &dir,
        &[
            ssp.to_str().unwrap(),
            "--model-exchange",
            "--name",
            "OscLagME",
        ],
    );
    assert_valid(&py, &me);
    let chain = drake_core::primitives::lti::LinearSystem::new(
        "chain",
        nalgebra::DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -4.0, -0.4, 0.0, 2.0, 0.0, -2.0]),
        nalgebra::DMatrix::zeros(3, 0),
        nalgebra::DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        nalgebra::DMatrix::zeros(2, 0),
    )
    .unwrap();
    let exact = simulate(
        &chain,
        (0.0, 2.0),
        Some(&[0.0, 1.0, 0.0]),
        &SimulationOptions::with_tolerance(1e-12),
    )
    .unwrap();
    compare(&py, &me, &dir, &["Osc.p", "Lag.y"], &[], 2.0, &|t| {
        exact.output.eval(t)
    });
    // Not a plain interconnection: a linear transformation is refused for Model Exchange.
    let unpacked = dir.join("scaled");
    drake_fmu::import::unpack(&ssp, &unpacked).unwrap();
    let ssd = unpacked.join("SystemStructure.ssd");
    let text = std::fs::read_to_string(&ssd).unwrap().replace(
        "endConnector=\"u\"/>",
        "endConnector=\"u\"><ssc:LinearTransformation factor=\"2\" offset=\"0\"/></ssd:Connection>",
    );
    std::fs::write(&ssd, text).unwrap();
    let scaled = dir.join("scaled.ssp");
    support::zip_dir(&unpacked, &scaled);
    let (ok, _, err) = drake(&[
        "export",
        scaled.to_str().unwrap(),
        "--model-exchange",
        "--out-dir",
        dir.join("none").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("linear transformation"), "{err}");
}

/// Malformed URDFs, model files and SSPs: the export fails and the error names the file,
/// the line and the element.
#[test]
fn malformed_inputs_name_the_file_line_and_element() {
    let dir = scratch("runtime-errors");
    let fail = |args: &[&str]| -> String {
        let mut a = vec!["export"];
        a.extend_from_slice(args);
        a.extend(["--out-dir", dir.to_str().unwrap()]);
        let (ok, out, err) = drake(&a);
        assert!(!ok, "drake {} succeeded:\n{out}", a.join(" "));
        assert!(
            !dir.read_dir().unwrap().any(|e| e
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "fmu")),
            "an FMU was written"
        );
        err
    };
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // URDF: a joint naming a missing link (line 5).
    let urdf = write(
        "Broken.urdf",
        "<robot name=\"r\">\n  <link name=\"a\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n  <link name=\"b\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n\n  <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"nowhere\"/><axis xyz=\"0 0 1\"/></joint>\n</robot>\n",
    );
    let e = fail(&[&urdf]);
    assert!(
        e.contains("Broken.urdf") && e.contains("line 5") && e.contains("'j'"),
        "{e}"
    );
    // URDF: not well-formed XML.
    let e = fail(&[&write(
        "Bad.urdf",
        "<robot name=\"r\">\n<link name=\"a\">\n</robot>\n",
    )]);
    assert!(e.contains("Bad.urdf") && e.contains("XML"), "{e}");
    // URDF: --inputs names a missing joint.
    let acrobot = root().join("examples/urdf/Acrobot.urdf");
    let e = fail(&[acrobot.to_str().unwrap(), "--inputs", "wrist"]);
    assert!(e.contains("inputs") && e.contains("wrist"), "{e}");

    // Linear (TOML): B has the wrong number of rows: names B and its line (3).
    let e = fail(&[
        "--linear",
        &write("Lti.toml", "A = [[0.0, 1.0], [-1.0, 0.0]]\n\nB = [[1.0]]\n"),
    ]);
    assert!(
        e.contains("Lti.toml, line 3: B:") && e.contains("2 rows"),
        "{e}"
    );
    // Linear (TOML): a syntax error, with line and column.
    let e = fail(&[
        "--linear",
        &write("Syntax.toml", "A = [[0.0]]\nB = [[1.0],, [2.0]]\n"),
    ]);
    assert!(e.contains("Syntax.toml, line 2"), "{e}");
    // Linear (JSON): a ragged matrix, and a string where a number goes.
    let e = fail(&[
        "--linear",
        &write("Ragged.json", "{\n  \"A\": [[0, 1], [2]]\n}\n"),
    ]);
    assert!(
        e.contains("Ragged.json, line 2: A:") && e.contains("row 2 has 1 entries"),
        "{e}"
    );
    let e = fail(&[
        "--linear",
        &write("Type.json", "{\n  \"A\": [[\"x\"]]\n}\n"),
    ]);
    assert!(
        e.contains("Type.json, line 2") && e.contains("expected f64"),
        "{e}"
    );
    // Linear: an unknown key.
    let e = fail(&["--linear", &write("Key.toml", "A = [[0.0]]\nE = [[1.0]]\n")]);
    assert!(
        e.contains("Key.toml") && e.contains("unknown field `E`"),
        "{e}"
    );

    // Polynomial: an unknown name in f[1] (line 3), at its character.
    let e = fail(&[
        "--polynomial",
        &write(
            "Poly.toml",
            "states = [\"x\", \"v\"]\n\nf = [\"v\", \"-x + w\"]\n",
        ),
    ]);
    assert!(
        e.contains("Poly.toml, line 3: f[1]:")
            && e.contains("unknown name 'w'")
            && e.contains("character 6"),
        "{e}"
    );

    // SSP: not an archive; an SSP whose component FMU is missing.
    let e = fail(&[&write("NotZip.ssp", "not a zip")]);
    assert!(e.contains("NotZip.ssp"), "{e}");
    let ssd = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" version=\"1.0\" name=\"s\">\n<ssd:System name=\"s\"><ssd:Elements><ssd:Component name=\"c\" source=\"resources/missing.fmu\"/></ssd:Elements></ssd:System>\n</ssd:SystemStructureDescription>\n";
    let sspdir = dir.join("missing");
    std::fs::create_dir_all(&sspdir).unwrap();
    std::fs::write(sspdir.join("SystemStructure.ssd"), ssd).unwrap();
    let ssp = dir.join("Missing.ssp");
    support::zip_dir(&sspdir, &ssp);
    let e = fail(&[ssp.to_str().unwrap()]);
    assert!(
        e.contains("Missing.ssp") && e.contains("missing.fmu"),
        "{e}"
    );
}

/// `drake compose` with N components and explicit wiring: a source, a lag and an acrobot
/// (unconnected), `--connect`, `--param` (the acrobot's gravity off) and `--start` (its
/// shoulder angle); in our master the lag follows the native cascade to the co-simulation's
/// first-order error, and the weightless acrobot keeps its start angle exactly.
#[test]
fn compose_wires_n_components_with_parameters_and_start_values() {
    let dir = scratch("runtime-compose");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let osc = write(
        "Osc.toml",
        "A = [[0.0, 1.0], [-4.0, -0.4]]\nC = [[1.0, 0.0]]\nstates = [\"p\", \"v\"]\noutputs = [\"y\"]\n",
    );
    let lag = write(
        "Lag.toml",
        "A = [[-2.0]]\nB = [[2.0]]\ninputs = [\"u\"]\noutputs = [\"y\"]\n",
    );
    let f_osc = export(&dir, &["--linear", osc.to_str().unwrap()]);
    let f_lag = export(&dir, &["--linear", lag.to_str().unwrap()]);
    let f_acro = export(
        &dir,
        &[root().join("examples/urdf/Acrobot.urdf").to_str().unwrap()],
    );
    let ssp = dir.join("three.ssp");
    let (ok, _, err) = drake(&[
        "compose",
        f_osc.to_str().unwrap(),
        f_lag.to_str().unwrap(),
        f_acro.to_str().unwrap(),
        "-o",
        ssp.to_str().unwrap(),
        "--names",
        "src,lag,arm",
        "--connect",
        "src.y=lag.u",
        "--start",
        "src.p=1",
        "--param",
        "arm.gravity_z=0",
        "--start",
        "arm.state.shoulder=0.3",
    ]);
    assert!(ok, "{err}");
    let csv = dir.join("three.csv");
    let (ok, _, err) = drake(&[
        "simulate",
        ssp.to_str().unwrap(),
        "--stop-time",
        "2",
        "--step-size",
        "0.001",
        "--output",
        csv.to_str().unwrap(),
        "--no-progress",
    ]);
    assert!(ok, "{err}");
    let t = support::Table::read(&csv);
    assert_eq!(t.rows.len(), 2001);
    let native = drake_core::primitives::lti::LinearSystem::new(
        "chain",
        nalgebra::DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -4.0, -0.4, 0.0, 2.0, 0.0, -2.0]),
        nalgebra::DMatrix::zeros(3, 0),
        nalgebra::DMatrix::from_row_slice(1, 3, &[0.0, 0.0, 1.0]),
        nalgebra::DMatrix::zeros(1, 0),
    )
    .unwrap();
    let sim = simulate(
        &native,
        (0.0, 2.0),
        Some(&[1.0, 0.0, 0.0]),
        &SimulationOptions::with_tolerance(1e-10),
    )
    .unwrap();
    let (ti, yi, si) = (0, col(&t.header, "lag.y"), col(&t.header, "arm.shoulder"));
    for r in &t.rows {
        // Held inputs over 1 ms steps: a first-order error of a few h |du/dt| (|du/dt| <= 2).
        let exact = sim.output.eval(r[ti])[0];
        assert!(
            (r[yi] - exact).abs() < 5e-3,
            "lag.y({}) = {} vs {exact}",
            r[ti],
            r[yi]
        );
        assert_eq!(r[si], 0.3, "the weightless acrobot moved at t = {}", r[ti]);
    }
    // Wrong wiring and bindings are refused naming them.
    for (args, want) in [
        (vec!["--connect", "src.nope=lag.u"], "nope"),
        (vec!["--connect", "src.y=ghost.u"], "no component 'ghost'"),
        (
            vec!["--connect", "src.y=lag.u", "--param", "src.p=1"],
            "cannot be bound as a parameter",
        ),
    ] {
        let mut a = vec![
            "compose",
            f_osc.to_str().unwrap(),
            f_lag.to_str().unwrap(),
            "-o",
            ssp.to_str().unwrap(),
            "--names",
            "src,lag",
        ];
        a.extend(args);
        let (ok, _, err) = drake(&a);
        assert!(!ok && err.contains(want), "{a:?}: {err}");
    }
}

/// The installed layout (`scripts/install.sh`: `PREFIX/bin/drake`, the runtimes in
/// `PREFIX/lib/drake`) exports a URDF, a linear model, an example and an SSP with no Rust
/// toolchain on the PATH and no environment, and the FMUs run.
#[test]
fn installed_binary_exports_without_a_toolchain() {
    let dir = scratch("runtime-installed");
    let prefix = dir.join("prefix");
    std::fs::create_dir_all(prefix.join("bin")).unwrap();
    std::fs::create_dir_all(prefix.join("lib/drake")).unwrap();
    let built = drake_bin();
    let target = built.parent().unwrap();
    std::fs::copy(&built, prefix.join("bin/drake")).unwrap();
    for lib in [
        "libdrake_fmu_runtime_cdylib.so",
        "libdrake_fmu_composite.so",
    ] {
        std::fs::copy(target.join(lib), prefix.join("lib/drake").join(lib)).unwrap();
    }
    let out = dir.join("fmus");
    let exe = prefix.join("bin/drake");
    let bare = |args: &[&str]| {
        let o = Command::new(&exe)
            .env_clear()
            .env("PATH", "/usr/bin:/bin")
            .args(args)
            .output()
            .unwrap();
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let urdf = root().join("examples/urdf/CartPole.urdf");
    let lti = root().join("examples/models/MassSpringDamper.toml");
    let (ok, err) = bare(&[
        "export",
        urdf.to_str().unwrap(),
        "SaturatedPlant",
        "Controller",
        "--linear",
        lti.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let ssp = out.join("loop.ssp");
    let f = |m: &str| out.join(format!("{m}.fmu")).to_str().unwrap().to_string();
    let (ok, err) = bare(&[
        "compose",
        "feedback",
        &f("SaturatedPlant"),
        &f("Controller"),
        "-o",
        ssp.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let (ok, err) = bare(&[
        "export",
        ssp.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    for m in [
        "CartPole",
        "MassSpringDamper",
        "SaturatedPlant_feedback_Controller",
    ] {
        // The library is stored (every master unzips it before loading: inflating it was
        // most of a load), the description and resources deflated.
        let mut z = zip::ZipArchive::new(std::fs::File::open(f(m)).unwrap()).unwrap();
        let mut libraries = 0;
        for i in 0..z.len() {
            let e = z.by_index(i).unwrap();
            let want = if e.name().starts_with("binaries/") {
                libraries += 1;
                zip::CompressionMethod::Stored
            } else {
                zip::CompressionMethod::Deflated
            };
            assert_eq!(e.compression(), want, "{m}: {}", e.name());
        }
        assert_eq!(libraries, 1, "{m}");
        let csv = dir.join(format!("{m}.csv"));
        let (ok, err) = bare(&[
            "simulate",
            &f(m),
            "--stop-time",
            "1",
            "--output",
            csv.to_str().unwrap(),
            "--no-progress",
        ]);
        assert!(ok, "{m}: {err}");
        assert!(support::Table::read(&csv).rows.len() > 10, "{m}");
    }
    // A user crate needs cargo, and says so.
    let (ok, err) = bare(&[
        "export",
        "--manifest-path",
        root()
            .join("examples/fmu-template/Cargo.toml")
            .to_str()
            .unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("cargo"), "{err}");
}
