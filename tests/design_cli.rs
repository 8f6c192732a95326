//! The design commands (`drake lqr`, `drake kalman`, `drake identify`, `drake trajopt`), each
//! on a plant FMU written in C for these tests (`tests/fixtures/fmus/CPendulum.c`, no
//! directional derivatives; `Lag.c` for identification) and on an FMU exported by `drake
//! export` (the `Pendulum` example; `examples/models/MassSpringDamper.toml`), checked against
//! python-control (the gains and Riccati solutions of the analytic linearization, or of `drake
//! linearize`'s), scipy (the zero-order-hold models behind fmpy's data) and numpy (collocation
//! defects of the analytic dynamics), and their `--export` FMUs validated by fmpy and run: the
//! controller closed around the C plant as an SSP (`drake compose feedback`) in our master, in
//! fmpy's `simulate_ssp` and in ecos, reaching upright;
//! the estimator in fmpy against its closed-form steady state; `drake trajopt --export`'s
//! TVLQR controller (the runtime's state_feedback kind) against core's TVLQR and
//! `StateFeedback` in this process, run in our importer and in fmpy, and closed around the C
//! plant in our master and in fmpy.
//!
//! Tolerances: the C plant is linearized by Ridders' differences (about 1e-9 relative), which
//! the Riccati solution carries over with its conditioning (order one here): gains to 1e-6
//! relative. The closed loops converge exponentially (closed-loop eigenvalues below -3 1/s),
//! so after 10 s the remaining error is below 1e-9 plus the integrators' tolerance.

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use drake_core::controllers::{tvlqr, StateFeedback};
use drake_core::trajectory::COEFFS;
use drake_core::{Frame, System, Trajectory};
use drake_fmu::import::{Fmu, FmuSystem, FmuSystemOptions, Interface};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;
use support::{drake, drake_json, fmu, python, run_python, scratch, validated_by_fmpy, Table};

const PI: &str = "3.141592653589793";

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not a number or matrix: {other}"),
    }
}

/// Parses python's `repr` of a flat list of floats, one list per line.
fn lists(out: &str) -> Vec<Vec<f64>> {
    out.lines()
        .filter(|l| l.starts_with('['))
        .map(|l| {
            l.trim_matches(|c| c == '[' || c == ']')
                .split(',')
                .filter(|s| !s.trim().is_empty())
                .map(|s| s.trim().parse().unwrap())
                .collect()
        })
        .collect()
}

fn assert_close(what: &str, ours: &[f64], theirs: &[f64], rel: f64) {
    assert_eq!(ours.len(), theirs.len(), "{what}: {ours:?} vs {theirs:?}");
    let scale = theirs.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    for (a, b) in ours.iter().zip(theirs) {
        assert!(
            (a - b).abs() <= rel * scale,
            "{what}: ours {ours:?} vs python-control {theirs:?}"
        );
    }
}

#[test]
fn lqr_designs_for_a_c_plant_fmu_and_its_exported_controller_balances_it() {
    let d = scratch("design_lqr");
    let plant = fmu("CPendulum");
    let c = d.join("PendulumLqr.fmu");
    let r = drake_json(&[
        "lqr",
        plant.to_str().unwrap(),
        "--at",
        &format!("theta={PI}"),
        "--q",
        "10,1",
        "--r",
        "1",
        "--export",
        c.to_str().unwrap(),
    ]);
    assert_eq!(r["states"], serde_json::json!(["theta", "omega"]));
    assert_eq!(r["inputs"], serde_json::json!(["tau"]));
    assert!(c.exists());
    let (k, s, e) = (
        flat(&r["K"]),
        flat(&r["S"]),
        flat(&r["closed_loop_eigenvalues"]),
    );
    let Some(py) = python() else { return };
    // The analytic linearization at upright: m = 1, l = 0.5, b = 0.1, g = 9.81.
    let code = r#"
import numpy as np, control
m, l, b, g = 1.0, 0.5, 0.1, 9.81
A = np.array([[0, 1], [g / l, -b / (m * l * l)]])
B = np.array([[0], [1 / (m * l * l)]])
K, S, E = control.lqr(A, B, np.diag([10.0, 1.0]), np.array([[1.0]]))
E = sorted(E, key=lambda z: (z.real, z.imag))
print(repr([float(x) for x in np.ravel(K)]))
print(repr([float(x) for x in np.ravel(S)]))
print(repr([float(v) for z in E for v in (z.real, z.imag)]))
"#;
    let want = lists(&run_python(&py, code, &[]));
    assert_close("K", &k, &want[0], 1e-6);
    assert_close("S", &s, &want[1], 1e-6);
    assert_close("closed-loop eigenvalues", &e, &want[2], 1e-6);
    validated_by_fmpy(&py, &c);

    // The loop closed around the C plant, from its start 0.14 rad off upright.
    let (ssp, t) = closed_loop(&d, &plant, &c, &[]);
    let theta = t.column("CPendulum.theta");
    assert_eq!(theta[0], 3.0);
    let last = *theta.last().unwrap();
    assert!((last - std::f64::consts::PI).abs() < 1e-6, "ours: {last}");
    let code = r#"
import sys
from fmpy.ssp.simulation import simulate_ssp
r = simulate_ssp(sys.argv[1], stop_time=10, step_size=0.001)
print(repr([float(r['CPendulum.theta'][0]), float(r['CPendulum.theta'][-1])]))
"#;
    let f = lists(&run_python(&py, code, &[ssp.to_str().unwrap()]));
    assert!((f[0][0] - 3.0).abs() < 1e-3, "fmpy start {:?}", f[0]);
    assert!(
        (f[0][1] - std::f64::consts::PI).abs() < 1e-6,
        "fmpy: {:?}",
        f[0]
    );

    // The same SSP in ecos (a third master: FMI 2.0 Co-Simulation SSPs), which prints 6
    // decimals: upright to 1e-6 (the loop's 1e-6 plus the printing's 5e-7).
    let Some(ecos) = support::ecos() else { return };
    let e = d.join("ecos");
    std::fs::create_dir_all(&e).unwrap();
    let out = Command::new(&ecos)
        .args(["simulate", "--path"])
        .arg(&ssp)
        .args(["--stopTime", "10", "--stepSize", "0.001"])
        .current_dir(&e)
        .env("TMPDIR", &e)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ecos: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = walk(&e)
        .into_iter()
        .find(|p| p.extension().is_some_and(|x| x == "csv"))
        .expect("ecos wrote no CSV");
    let t = Table::read(&csv);
    let theta = t.column("CPendulum::theta[REAL]");
    let time = t.column("time");
    assert!((theta[0] - 3.0).abs() < 1e-6, "ecos start {}", theta[0]);
    assert!(
        (time.last().unwrap() - 10.0).abs() < 1e-6,
        "ecos ran to 10 s: {:?}",
        time.last()
    );
    let last = *theta.last().unwrap();
    assert!((last - std::f64::consts::PI).abs() < 2e-6, "ecos: {last}");
}

/// `drake lqr` on the pendulum exported by `drake export` (the `Pendulum` example, whose
/// Jacobians are exact): gains, Riccati solution and closed-loop eigenvalues against
/// python-control on the analytic linearization at upright (1e-9 relative: only the Riccati
/// solvers' rounding differs), and the exported controller passes fmpy's validation.
#[test]
fn lqr_designs_for_an_exported_fmu() {
    let d = scratch("design_lqr_exported");
    let (ok, out, err) = drake(&["export", "Pendulum", "--out-dir", d.to_str().unwrap()]);
    assert!(ok, "export:\n{out}\n{err}");
    let plant = d.join("Pendulum.fmu");
    let c = d.join("PendulumLqr.fmu");
    let r = drake_json(&[
        "lqr",
        plant.to_str().unwrap(),
        "--at",
        &format!("state.theta={PI}"),
        "--q",
        "10,1",
        "--r",
        "1",
        "--export",
        c.to_str().unwrap(),
    ]);
    assert_eq!(
        r["states"],
        serde_json::json!(["state.theta", "state.thetadot"])
    );
    assert!(c.exists());
    let Some(py) = python() else { return };
    let code = r#"
import numpy as np, control
m, l, b, g = 1.0, 0.5, 0.1, 9.81
A = np.array([[0, 1], [g / l, -b / (m * l * l)]])
B = np.array([[0], [1 / (m * l * l)]])
K, S, E = control.lqr(A, B, np.diag([10.0, 1.0]), np.array([[1.0]]))
E = sorted(E, key=lambda z: (z.real, z.imag))
print(repr([float(x) for x in np.ravel(K)]))
print(repr([float(x) for x in np.ravel(S)]))
print(repr([float(v) for z in E for v in (z.real, z.imag)]))
"#;
    let want = lists(&run_python(&py, code, &[]));
    assert_close("K", &flat(&r["K"]), &want[0], 1e-9);
    assert_close("S", &flat(&r["S"]), &want[1], 1e-9);
    assert_close(
        "closed-loop eigenvalues",
        &flat(&r["closed_loop_eigenvalues"]),
        &want[2],
        1e-9,
    );
    validated_by_fmpy(&py, &c);
}

#[test]
fn lqr_discrete_matches_python_control_on_the_zero_order_hold_model() {
    let d = scratch("design_dlqr");
    let plant = fmu("CPendulum");
    let c = d.join("PendulumDlqr.fmu");
    let r = drake_json(&[
        "lqr",
        plant.to_str().unwrap(),
        "--at",
        &format!("theta={PI}"),
        "--q",
        "10,1",
        "--r",
        "1",
        "--discrete",
        "0.05",
        "--export",
        c.to_str().unwrap(),
    ]);
    assert_eq!(r["period"].as_f64(), Some(0.05));
    let Some(py) = python() else { return };
    let code = r#"
import numpy as np, control, scipy.signal
m, l, b, g = 1.0, 0.5, 0.1, 9.81
A = np.array([[0, 1], [g / l, -b / (m * l * l)]])
B = np.array([[0], [1 / (m * l * l)]])
Ad, Bd, *_ = scipy.signal.cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), 0.05, method='zoh')
K, S, E = control.dlqr(Ad, Bd, np.diag([10.0, 1.0]), np.array([[1.0]]))
print(repr([float(x) for x in np.ravel(K)]))
print(repr([float(x) for x in np.ravel(S)]))
"#;
    let want = lists(&run_python(&py, code, &[]));
    assert_close("K", &flat(&r["K"]), &want[0], 1e-6);
    assert_close("S", &flat(&r["S"]), &want[1], 1e-6);
    validated_by_fmpy(&py, &c);
}

#[test]
fn kalman_designs_for_an_exported_fmu_and_its_estimator_runs_in_fmpy() {
    let d = scratch("design_kalman");
    let (ok, out, err) = drake(&["export", "Pendulum", "--out-dir", d.to_str().unwrap()]);
    assert!(ok, "export:\n{out}\n{err}");
    let plant = d.join("Pendulum.fmu");
    let at = format!("state.theta={PI}");
    let lin = drake_json(&["linearize", plant.to_str().unwrap(), "--at", &at]);
    let e = d.join("PendulumKalman.fmu");
    let r = drake_json(&[
        "kalman",
        plant.to_str().unwrap(),
        "--at",
        &at,
        "--w",
        "0,0.1",
        "--v",
        "0.01,0.02",
        "--export",
        e.to_str().unwrap(),
    ]);
    let Some(py) = python() else { return };
    // Gains of drake linearize's A, C by python-control; then the estimator FMU in fmpy with
    // the measurement held 0.1 rad off the point: its steady state solves
    // 0 = (A - L C) (x̂ - x0) + L dy, i.e. x̂ = x0 - (A - L C)⁻¹ L dy.
    let code = r#"
import sys, json, numpy as np, control
from fmpy import simulate_fmu
lin = json.loads(sys.argv[1])
A, C = np.array(lin['A']), np.array(lin['C'])
L, P, E = control.lqe(A, np.eye(2), C, np.diag([0.0, 0.1]), np.diag([0.01, 0.02]))
print(repr([float(x) for x in np.ravel(L)]))
print(repr([float(x) for x in np.ravel(P)]))
x0 = np.array([np.pi, 0.0]); dy = np.array([0.1, 0.0])
want = x0 - np.linalg.solve(A - L @ C, L @ dy)
r = simulate_fmu(sys.argv[2], stop_time=10, output_interval=0.01,
                 start_values={'theta': np.pi + 0.1, 'thetadot': 0.0, 'tau': 0.0})
print(repr([float(r['state.theta_hat'][-1]), float(r['state.thetadot_hat'][-1])]))
print(repr([float(v) for v in want]))
"#;
    let want = lists(&run_python(
        &py,
        code,
        &[&lin.to_string(), e.to_str().unwrap()],
    ));
    assert_close("L", &flat(&r["L"]), &want[0], 1e-6);
    assert_close("P", &flat(&r["P"]), &want[1], 1e-6);
    validated_by_fmpy(&py, &e);
    // The estimate's error decays with the observer eigenvalues (below -3 1/s): after 10 s
    // only fmpy's CVode error remains (its default relative tolerance 1e-4 of the transient,
    // which has decayed by e^-30), well below 1e-5 of the O(1) state.
    assert_close("fmpy's steady estimate", &want[2], &want[3], 1e-5);
}

/// `drake kalman` on the C pendulum (outputs theta and omega: `C = I`; linearized by
/// Ridders' differences): `L` and `P` against python-control's `lqe` on the analytic
/// linearization at upright (1e-6 relative, as the LQR gains of the C plant), and the
/// estimator FMU passes fmpy's validation.
#[test]
fn kalman_designs_for_a_c_plant_fmu() {
    let d = scratch("design_kalman_c");
    let plant = fmu("CPendulum");
    let e = d.join("CPendulumKalman.fmu");
    let r = drake_json(&[
        "kalman",
        plant.to_str().unwrap(),
        "--at",
        &format!("theta={PI}"),
        "--w",
        "0,0.1",
        "--v",
        "0.01,0.02",
        "--export",
        e.to_str().unwrap(),
    ]);
    assert!(e.exists());
    let Some(py) = python() else { return };
    let code = r#"
import numpy as np, control
m, l, b, g = 1.0, 0.5, 0.1, 9.81
A = np.array([[0, 1], [g / l, -b / (m * l * l)]])
L, P, E = control.lqe(A, np.eye(2), np.eye(2), np.diag([0.0, 0.1]), np.diag([0.01, 0.02]))
print(repr([float(x) for x in np.ravel(L)]))
print(repr([float(x) for x in np.ravel(P)]))
"#;
    let want = lists(&run_python(&py, code, &[]));
    assert_close("L", &flat(&r["L"]), &want[0], 1e-6);
    assert_close("P", &flat(&r["P"]), &want[1], 1e-6);
    validated_by_fmpy(&py, &e);
}

#[test]
fn design_errors_name_the_flag() {
    let plant = fmu("CPendulum");
    let p = plant.to_str().unwrap();
    let (ok, _, err) = drake(&["lqr", p, "--q", "10", "--r", "1"]);
    assert!(
        !ok && err.contains("--q 10: 1 diagonal entries, the model needs 2"),
        "{err}"
    );
    let (ok, _, err) = drake(&["lqr", p, "--q", "10,1", "--r", "1"]);
    assert!(!ok && err.contains("equilibrium"), "{err}");
    let (ok, _, err) = drake(&[
        "kalman",
        p,
        "--at",
        &format!("theta={PI}"),
        "--w",
        "1,x",
        "--v",
        "1,1",
    ]);
    assert!(!ok && err.contains("'x' is not a finite number"), "{err}");
    let (ok, _, err) = drake(&[
        "lqr",
        p,
        "--at",
        &format!("theta={PI}"),
        "--q",
        "10,1",
        "--r",
        "1",
        "--export",
        "c.zip",
    ]);
    assert!(!ok && err.contains("must end in .fmu"), "{err}");
    let at = format!("theta={PI}");
    let lqr = |extra: &[&str]| {
        let mut a = vec!["lqr", p, "--at", &at, "--q", "10,1", "--r", "1"];
        a.extend_from_slice(extra);
        drake(&a)
    };
    let (ok, _, err) = lqr(&["--input-limits", "-2,2"]);
    assert!(
        !ok && err.contains("--input-limits shapes the exported controller"),
        "{err}"
    );
    let (ok, _, err) = lqr(&["--input-limits", "2,-2", "--export", "c.fmu"]);
    assert!(
        !ok && err.contains("--input-limits 2,-2: expected LO,HI with LO <= HI"),
        "{err}"
    );
    let trajopt = |bounds: &str| {
        drake(&[
            "trajopt",
            p,
            "--to",
            &at,
            "--duration",
            "3",
            "--output",
            "plan.csv",
            "--state-bounds",
            bounds,
        ])
    };
    let (ok, _, err) = trajopt("x=-1:1");
    assert!(
        !ok && err.contains("--state-bounds x=-1:1: no state 'x' (states: theta, omega)"),
        "{err}"
    );
    let (ok, _, err) = trajopt("theta=1:-1");
    assert!(
        !ok && err.contains("--state-bounds theta=1:-1: LO > HI"),
        "{err}"
    );
    let (ok, _, err) = trajopt("theta=a:1");
    assert!(!ok && err.contains("expected NAME=LO:HI"), "{err}");
}

/// `drake identify` on noise-free data of a known discrete system (written by numpy): the
/// similarity invariants of the identified model (eigenvalues of `A`, Markov parameters
/// `D, C B, C A B, ...`) are the true ones to rounding (1e-8 relative; the subspace method is
/// exact on noise-free data of the right order), and the exported model FMU passes fmpy.
#[test]
fn identify_recovers_a_known_system_and_exports_it() {
    let Some(py) = python() else { return };
    let d = scratch("design_identify");
    let csv = d.join("data.csv");
    let code = r#"
import sys, numpy as np
A = np.array([[0.9, 0.2], [-0.3, 0.7]]); B = np.array([[0.5], [1.0]]); C = np.array([[1.0, -0.4]])
rng = np.random.default_rng(3)
N = 400; u = rng.choice([-1.0, 1.0], size=N); x = np.array([0.2, -0.1]); rows = []
for k in range(N):
    rows.append((0.1 * k, u[k], float((C @ x)[0])))
    x = A @ x + B[:, 0] * u[k]
np.savetxt(sys.argv[1], rows, delimiter=',', header='time,u,y', comments='')
ev = sorted(np.linalg.eigvals(A), key=lambda z: (z.real, z.imag))
print(repr([float(v) for z in ev for v in (z.real, z.imag)]))
print(repr([0.0] + [float((C @ np.linalg.matrix_power(A, k) @ B)[0, 0]) for k in range(6)]))
"#;
    let want = lists(&run_python(&py, code, &[csv.to_str().unwrap()]));
    let m = d.join("Identified.fmu");
    let r = drake_json(&[
        "identify",
        csv.to_str().unwrap(),
        "--inputs",
        "u",
        "--outputs",
        "y",
        "--order",
        "2",
        "--export",
        m.to_str().unwrap(),
    ]);
    assert!(
        (r["period"].as_f64().unwrap() - 0.1).abs() < 1e-12,
        "{}",
        r["period"]
    );
    let code = r#"
import sys, json, numpy as np
r = json.loads(sys.argv[1])
A, B, C, D = (np.array(r[k]) for k in 'ABCD')
ev = sorted(np.linalg.eigvals(A), key=lambda z: (z.real, z.imag))
print(repr([float(v) for z in ev for v in (z.real, z.imag)]))
print(repr([float(D[0, 0])] + [float((C @ np.linalg.matrix_power(A, k) @ B)[0, 0]) for k in range(6)]))
"#;
    let ours = lists(&run_python(&py, code, &[&r.to_string()]));
    assert_close("eigenvalues", &ours[0], &want[0], 1e-8);
    assert_close("Markov parameters", &ours[1], &want[1], 1e-8);
    assert!(
        flat(&r["fit"]["nrmse"])[0] > 1.0 - 1e-8 && flat(&r["fit"]["rms_error"])[0] < 1e-8,
        "{}",
        r["fit"]
    );
    validated_by_fmpy(&py, &m);
}

/// Data of `fmu` (input `u`, output `y`) simulated by fmpy (Co-Simulation, communication step
/// 0.1 s, a random +-1 input held over each step, relative tolerance 1e-10 where the FMU
/// takes one) written as `time,u,y` to `csv`; returns the zero-order-hold discretization's
/// eigenvalues and Markov parameters (`D, C B, C A B, ...`) of the continuous model `abcd`
/// (JSON `[A, B, C, D]`) by scipy.
fn fmu_data(py: &Path, fmu: &Path, u: &str, y: &str, abcd: &str, csv: &Path) -> Vec<Vec<f64>> {
    let code = r#"
import sys, json, numpy as np, scipy.signal
from fmpy import simulate_fmu
fmu, u, y, abcd, csv = sys.argv[1:6]
h, N = 0.1, 300
rng = np.random.default_rng(5)
uu = rng.choice([-1.0, 1.0], size=N + 1)
sig = np.array([(k * h, uu[k]) for k in range(N + 1)], dtype=[('time', np.float64), (u, np.float64)])
r = simulate_fmu(fmu, fmi_type='CoSimulation', stop_time=N * h, output_interval=h, input=sig,
                 output=[y], relative_tolerance=1e-10)
assert len(r) == N + 1 and abs(r['time'][N] - N * h) < 1e-9, r['time']
rows = [(k * h, uu[k], float(r[y][k])) for k in range(N)]
np.savetxt(csv, rows, delimiter=',', header='time,' + u + ',' + y, comments='')
A, B, C, D = (np.array(m, dtype=float) for m in json.loads(abcd))
Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), h, method='zoh')
ev = sorted(np.linalg.eigvals(Ad), key=lambda z: (z.real, z.imag))
print(repr([float(v) for z in ev for v in (z.real, z.imag)]))
print(repr([float(Dd[0, 0])] + [float((Cd @ np.linalg.matrix_power(Ad, k) @ Bd)[0, 0]) for k in range(6)]))
"#;
    lists(&run_python(
        py,
        code,
        &[fmu.to_str().unwrap(), u, y, abcd, csv.to_str().unwrap()],
    ))
}

/// `drake identify` of `csv` (order `order`), the model's eigenvalues and Markov parameters
/// against `want` (from [`fmu_data`]) to `rel`; the exported model passes fmpy.
fn identify_against(
    py: &Path,
    csv: &Path,
    u: &str,
    y: &str,
    order: usize,
    want: &[Vec<f64>],
    rel: f64,
) {
    let m = csv.with_file_name("Identified.fmu");
    let order = order.to_string();
    let r = drake_json(&[
        "identify",
        csv.to_str().unwrap(),
        "--inputs",
        u,
        "--outputs",
        y,
        "--order",
        &order,
        "--export",
        m.to_str().unwrap(),
    ]);
    let code = r#"
import sys, json, numpy as np
r = json.loads(sys.argv[1])
A, B, C, D = (np.array(r[k]) for k in 'ABCD')
ev = sorted(np.linalg.eigvals(A), key=lambda z: (z.real, z.imag))
print(repr([float(v) for z in ev for v in (z.real, z.imag)]))
print(repr([float(D[0, 0])] + [float((C @ np.linalg.matrix_power(A, k) @ B)[0, 0]) for k in range(6)]))
"#;
    let ours = lists(&run_python(py, code, &[&r.to_string()]));
    assert_close("eigenvalues", &ours[0], &want[0], rel);
    assert_close("Markov parameters", &ours[1], &want[1], rel);
    validated_by_fmpy(py, &m);
}

/// `drake identify` on data of the C first-order lag (`der(x) = (u - x) / T`, `T = 1`; RK4
/// with 1 ms substeps inside each step, so the data are the zero-order-hold model's to about
/// 1e-13): the identified model's invariants are the ZOH discretization's to 1e-8.
#[test]
fn identify_recovers_a_c_plant_fmu_from_its_data() {
    let Some(py) = python() else { return };
    let d = scratch("design_identify_c");
    let csv = d.join("data.csv");
    let want = fmu_data(
        &py,
        &fmu("Lag"),
        "u",
        "y",
        "[[[-1.0]], [[1.0]], [[1.0]], [[0.0]]]",
        &csv,
    );
    identify_against(&py, &csv, "u", "y", 1, &want, 1e-8);
}

/// `drake identify` on data of the mass-spring-damper exported by `drake export --linear`
/// (examples/models/MassSpringDamper.toml, from its start `x0 = (1, 0)`; our Co-Simulation
/// at relative tolerance 1e-10, measured 6e-12 off): the invariants are the ZOH
/// discretization's to 1e-8 (a sample of delay or a wrong input hold would be off by 1e-2).
#[test]
fn identify_recovers_an_exported_fmu_from_its_data() {
    let Some(py) = python() else { return };
    let d = scratch("design_identify_exported");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let model = format!("{root}/examples/models/MassSpringDamper.toml");
    let (ok, out, err) = drake(&[
        "export",
        "--linear",
        &model,
        "--out-dir",
        d.to_str().unwrap(),
    ]);
    assert!(ok, "export:\n{out}\n{err}");
    let csv = d.join("data.csv");
    let want = fmu_data(
        &py,
        &d.join("MassSpringDamper.fmu"),
        "force",
        "position_out",
        "[[[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]]",
        &csv,
    );
    identify_against(&py, &csv, "force", "position_out", 2, &want, 1e-8);
}

/// `drake trajopt` on the pendulum exported by `drake export` (the same swing-up as the C
/// pendulum's below): boundary states, limits, and the Hermite-Simpson equations of the
/// analytic dynamics recomputed by numpy to 1e-8.
#[test]
fn trajopt_plans_a_swing_up_of_an_exported_fmu() {
    let d = scratch("design_trajopt_exported");
    let (ok, out, err) = drake(&["export", "Pendulum", "--out-dir", d.to_str().unwrap()]);
    assert!(ok, "export:\n{out}\n{err}");
    let plant = d.join("Pendulum.fmu");
    let csv = d.join("plan.csv");
    let r = drake_json(&[
        "trajopt",
        plant.to_str().unwrap(),
        "--from",
        "state.theta=0,state.thetadot=0",
        "--to",
        &format!("state.theta={PI},state.thetadot=0"),
        "--duration",
        "3",
        "--knots",
        "31",
        "--input-limits",
        "-3,3",
        "--output",
        csv.to_str().unwrap(),
    ]);
    check_swing_up_plan(&r, &csv, "state.theta", "state.thetadot");
}

/// A pendulum swing-up plan (`drake trajopt` from hanging to upright in 3 s, `|tau| <= 3`, 31
/// knots; the plan's CSV has the columns `time`, `theta`, `omega`, `tau` under the FMU's
/// names): converged, feasible to 1e-8, meeting its boundary states and limits with the
/// limit active, and its knots satisfy the Hermite-Simpson collocation equations of the
/// pendulum's analytic dynamics (m = 1, l = 0.5, b = 0.1, recomputed by numpy, not through
/// the FMU) to 1e-8, the solver's feasibility tolerance.
fn check_swing_up_plan(r: &Value, csv: &Path, theta: &str, omega: &str) {
    assert_eq!(r["converged"], Value::Bool(true), "{r}");
    assert!(r["constraint_violation"].as_f64().unwrap() < 1e-8, "{r}");
    let t = Table::read(csv);
    assert_eq!(t.header, ["time", theta, omega, "tau"]);
    let (th, om, tau) = (t.column(theta), t.column(omega), t.column("tau"));
    assert_eq!(th.len(), 31);
    assert!(th[0].abs() < 1e-8 && om[0].abs() < 1e-8);
    assert!((th[30] - std::f64::consts::PI).abs() < 1e-8 && om[30].abs() < 1e-8);
    assert!(tau.iter().all(|u| u.abs() <= 3.0 + 1e-8), "{tau:?}");
    assert!(
        tau.iter().any(|u| u.abs() > 2.9),
        "the limit is active: {tau:?}"
    );
    let Some(py) = python() else { return };
    // numpy's genfromtxt drops the dots of the column names.
    let (th_py, om_py) = (theta.replace('.', ""), omega.replace('.', ""));
    let code = r#"
import sys, numpy as np
d = np.genfromtxt(sys.argv[1], delimiter=',', names=True)
m, l, b, g = 1.0, 0.5, 0.1, 9.81
def f(x, u):
    return np.array([x[1], (u - b * x[1] - m * g * l * np.sin(x[0])) / (m * l * l)])
X = np.stack([d[sys.argv[2]], d[sys.argv[3]]], axis=1); U = d['tau']; h = d['time'][1] - d['time'][0]
worst = 0.0
for k in range(len(U) - 1):
    fk, fk1 = f(X[k], U[k]), f(X[k + 1], U[k + 1])
    xc = (X[k] + X[k + 1]) / 2 + h / 8 * (fk - fk1)
    fc = f(xc, (U[k] + U[k + 1]) / 2)
    worst = max(worst, np.abs(X[k + 1] - X[k] - h / 6 * (fk + 4 * fc + fk1)).max())
print(repr([float(worst)]))
"#;
    let worst = lists(&run_python(
        &py,
        code,
        &[csv.to_str().unwrap(), &th_py, &om_py],
    ))[0][0];
    assert!(worst < 1e-8, "collocation defect {worst}");
}

/// `drake trajopt` swings the C pendulum up (from hanging to upright in 3 s, `|tau| <= 3`):
/// the plan meets its boundary states and limits, and its knots satisfy the Hermite-Simpson
/// collocation equations of the pendulum's analytic dynamics (recomputed by numpy, not
/// through the FMU) to 1e-8, the solver's feasibility tolerance.
#[test]
fn trajopt_plans_a_swing_up_of_a_c_plant_fmu() {
    let d = scratch("design_trajopt");
    let plant = fmu("CPendulum");
    let csv = d.join("plan.csv");
    let r = drake_json(&[
        "trajopt",
        plant.to_str().unwrap(),
        "--from",
        "theta=0,omega=0",
        "--to",
        &format!("theta={PI},omega=0"),
        "--duration",
        "3",
        "--knots",
        "31",
        "--input-limits",
        "-3,3",
        "--output",
        csv.to_str().unwrap(),
    ]);
    check_swing_up_plan(&r, &csv, "theta", "omega");
}

/// `drake compose feedback plant controller [--start NAME=VALUE ...] -o dir/loop.ssp`, then
/// `drake simulate` of it in our master for 10 s at 1 ms steps: the SSP and the result.
fn closed_loop(dir: &Path, plant: &Path, controller: &Path, starts: &[&str]) -> (PathBuf, Table) {
    let ssp = dir.join("loop.ssp");
    let mut args = vec![
        "compose",
        "feedback",
        plant.to_str().unwrap(),
        controller.to_str().unwrap(),
    ];
    for s in starts {
        args.extend(["--start", s]);
    }
    args.extend(["-o", ssp.to_str().unwrap()]);
    let (ok, out, err) = drake(&args);
    assert!(ok, "compose:\n{out}\n{err}");
    let csv = dir.join("loop.csv");
    let (ok, out, err) = drake(&[
        "simulate",
        ssp.to_str().unwrap(),
        "--stop-time",
        "10",
        "--step-size",
        "0.001",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "simulate:\n{out}\n{err}");
    (ssp, Table::read(&csv))
}

/// The three trajectories of an exported state_feedback FMU's model file, as core's
/// trajectories (`Trajectory::from_parts`): `(K, x0, u0)`, and the model file as JSON.
fn exported_law(fmu: &Path, n: usize, m: usize) -> (Trajectory, Trajectory, Trajectory, Value) {
    let file = std::fs::File::open(fmu).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut zip.by_name("resources/drake-model.json").unwrap(),
        &mut text,
    )
    .unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["model"]["kind"], "state_feedback", "{text:.200}");
    let tr = |key: &str, dim: usize| {
        let t = &v["model"][key];
        let mut coeffs = Vec::new();
        for piece in t["coefficients"].as_array().unwrap() {
            let piece = piece.as_array().unwrap();
            assert_eq!(piece.len(), dim, "{key}");
            for e in piece {
                let e = flat(e);
                coeffs.extend_from_slice(&e);
                coeffs.extend(std::iter::repeat_n(0.0, COEFFS - e.len()));
            }
        }
        let starts = t
            .get("segment_starts")
            .map_or(vec![0], |s| flat(s).iter().map(|&k| k as usize).collect());
        Trajectory::from_parts(
            Frame::indexed(key, key, dim),
            flat(&t["t0"]),
            flat(&t["t1"]),
            coeffs,
            starts,
        )
        .unwrap()
    };
    (tr("K", n * m), tr("x0", n), tr("u0", m), v)
}

/// The C pendulum's dynamics in Rust (m = 1, l = 0.5, b = 0.1, g = 9.81), for core's TVLQR in
/// this process.
struct Pendulum;

impl System for Pendulum {
    fn name(&self) -> &str {
        "pendulum"
    }
    fn num_continuous_states(&self) -> usize {
        2
    }
    fn num_inputs(&self) -> usize {
        1
    }
    fn num_outputs(&self) -> usize {
        2
    }
    fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xdot: &mut [f64]) -> drake_core::Result<()> {
        let (m, l, b, g) = (1.0, 0.5, 0.1, 9.81);
        xdot[0] = x[1];
        xdot[1] = (u[0] - b * x[1] - m * g * l * x[0].sin()) / (m * l * l);
        Ok(())
    }
    fn dynamics_jacobian(
        &self,
        _t: f64,
        x: &[f64],
        _u: &[f64],
        a: &mut [f64],
        b: &mut [f64],
    ) -> drake_core::Result<bool> {
        // Column-major: A = [[0, 1], [-g/l cos(theta), -b/(m l^2)]], B = [0, 1/(m l^2)].
        a.copy_from_slice(&[0.0, -9.81 / 0.5 * x[0].cos(), 1.0, -0.1 / 0.25]);
        b.copy_from_slice(&[0.0, 4.0]);
        Ok(true)
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> drake_core::Result<()> {
        y.copy_from_slice(x);
        Ok(())
    }
}

/// `drake trajopt --export` writes the TVLQR controller of the plan (the swing-up of the C
/// pendulum with the final input 0, so that the plan ends at an equilibrium).
///
/// - The FMU passes fmpy's validation.
/// - Its data is the TVLQR of the plan: `x0(t)` passes through the plan's knots, and `K(t)`
///   at its samples is `R⁻¹ Bᵀ S(t)` of core's TVLQR computed in this process on the
///   pendulum's analytic dynamics along the same nominal (to 1e-5 of max |K|: the two Riccati
///   integrations run at rtol = atol = 1e-8 and differ only in the plant's Jacobians,
///   Ridders' differences of the C FMU against the analytic ones, about 1e-9 relative).
/// - Its output, in our importer (`FmuSystem`, Model Exchange) and in fmpy (Model Exchange,
///   the state as an input table), with the nominal state as input is `u0(t)`, and with a
///   perturbed state `u0(t) - K(t) (x - x0(t))` of core's `StateFeedback` over the exported
///   trajectories, to 1e-12 relative (rounding), inside the plan and after its end (where
///   the final law is held).
/// - Closed around the C plant (`drake compose feedback`) from 0.1 rad and 0.2 rad/s off the
///   plan's start, the loop reaches upright in our master and in fmpy's `simulate_ssp`: after
///   the plan's end (3 s) the law is the LQR at upright (`Qf` = its `S`), whose slowest
///   closed-loop eigenvalue `s` decays the remaining error by `e^(s (10 - 3))`; the bound is
///   10 times the error at 3 s times that, plus 1e-7 (the plan meets its final state to 1e-8).
#[test]
fn trajopt_exports_the_tvlqr_controller_that_stabilizes_the_plan() {
    let d = scratch("design_trajopt_tvlqr");
    let plant = fmu("CPendulum");
    let csv = d.join("plan.csv");
    let c = d.join("PendulumTvlqr.fmu");
    let r = drake_json(&[
        "trajopt",
        plant.to_str().unwrap(),
        "--from",
        "theta=0,omega=0",
        "--to",
        &format!("theta={PI},omega=0"),
        "--duration",
        "3",
        "--knots",
        "31",
        "--input-limits",
        "-3,3",
        "--final-input",
        "tau=0",
        "--output",
        csv.to_str().unwrap(),
        "--q",
        "10,1",
        "--export",
        c.to_str().unwrap(),
    ]);
    assert_eq!(r["converged"], Value::Bool(true), "{r}");
    assert_eq!(r["export"].as_str(), c.to_str(), "{r}");
    assert!(c.exists());
    let plan = Table::read(&csv);
    let tau = plan.column("tau");
    assert!(tau[30].abs() < 1e-8, "the final input is imposed: {tau:?}");

    // The data: x0 through the knots; K = R⁻¹ Bᵀ S of core's TVLQR on the analytic pendulum.
    let (k, x0, u0, _) = exported_law(&c, 2, 1);
    assert_eq!(x0.span(), Some((0.0, 3.0)));
    for (row, t) in plan.rows.iter().zip(plan.column("time")) {
        let (x, u) = (x0.eval_after(t), u0.eval_after(t));
        assert_close("x0 at a knot", &x, &row[1..3], 1e-12);
        assert_close("u0 at a knot", &u, &row[3..4], 1e-12);
    }
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![10.0, 1.0]));
    let rr = DMatrix::identity(1, 1);
    let qf = DMatrix::from_row_slice(2, 2, &flat(&r["tvlqr"]["Qf"]));
    let ours = tvlqr(&Pendulum, &x0, &u0, &q, &rr, &qf, 1e-8).unwrap();
    let scale = (0..k.num_pieces())
        .map(|p| {
            k.eval(k.piece_span(p).0)
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()))
        })
        .fold(0.0, f64::max);
    for t in k.sample_times() {
        let s = ours.s_at(t);
        let want = [4.0 * s[(1, 0)], 4.0 * s[(1, 1)]];
        let got = k.eval_after(t);
        for i in 0..2 {
            assert!(
                (got[i] - want[i]).abs() <= 1e-5 * scale,
                "K({t}): exported {got:?}, in process {want:?}"
            );
        }
    }

    // The output against core's law over the exported trajectories, in our importer.
    let law = StateFeedback::time_varying("tvlqr", k, x0.clone(), u0.clone()).unwrap();
    let grid: Vec<f64> = (0..=70).map(|i| i as f64 * 0.05).collect();
    let dx = [0.05, -0.1];
    let expected = |t: f64, x: &[f64]| {
        let mut u = [0.0];
        law.law(t, x, &mut u);
        u[0]
    };
    let after = [3.0, -0.1];
    let (mut a, mut b) = ([0.0], [0.0]);
    law.law(3.0, &after, &mut a);
    law.law(3.4, &after, &mut b);
    assert_eq!(a, b, "after the plan's end the final law is held");
    let close = |what: &str, t: f64, got: f64, want: f64| {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{what} at t = {t}: FMU {got}, in process {want}"
        );
    };
    let imported = FmuSystem::new(
        &Fmu::open(&c).unwrap(),
        &FmuSystemOptions {
            interface: Some(Interface::ModelExchange),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(imported.input_frame().coordinates(), ["theta", "omega"]);
    assert_eq!(imported.output_frame().coordinates(), ["tau"]);
    let xs = imported.initial().to_vec();
    let mut inputs = String::from("time,theta,omega\n");
    for &t in &grid {
        let x = x0.eval(t);
        let xp = [x[0] + dx[0], x[1] + dx[1]];
        let mut y = [0.0];
        imported.output(t, &xs, &x, &mut y).unwrap();
        close("nominal (ours)", t, y[0], u0.eval(t)[0]);
        imported.output(t, &xs, &xp, &mut y).unwrap();
        close("perturbed (ours)", t, y[0], expected(t, &xp));
        inputs.push_str(&format!("{t},{},{}\n", xp[0], xp[1]));
    }
    // The closed loop from off the plan's start, in our master and in fmpy.
    let (ssp, t) = closed_loop(
        &d,
        &plant,
        &c,
        &["CPendulum.theta=0.1", "CPendulum.omega=0.2"],
    );
    let (time, theta, omega) = (
        t.column("time"),
        t.column("CPendulum.theta"),
        t.column("CPendulum.omega"),
    );
    assert_eq!((theta[0], omega[0]), (0.1, 0.2));
    // The final LQR's slowest decay rate (A - B K at upright).
    let ke = flat(&r["tvlqr"]["K_end"]);
    let (a11, a12, a21, a22) = (0.0, 1.0, 9.81 / 0.5 - 4.0 * ke[0], -0.4 - 4.0 * ke[1]);
    let (tr, det) = (a11 + a22, a11 * a22 - a12 * a21);
    let disc = tr * tr / 4.0 - det;
    let slowest = if disc >= 0.0 {
        tr / 2.0 + disc.sqrt()
    } else {
        tr / 2.0
    };
    assert!(slowest < -1.0, "the final LQR is stable: {slowest}");
    let bound = |e3: f64| 10.0 * e3 * (slowest * 7.0).exp() + 1e-7;
    let at3 = time.iter().position(|&s| s >= 3.0).unwrap();
    let e3 = (theta[at3] - std::f64::consts::PI).abs() + omega[at3].abs();
    assert!(e3 < 0.1, "the loop tracks the plan: error {e3} at 3 s");
    let (th, om) = (*theta.last().unwrap(), *omega.last().unwrap());
    let err10 = (th - std::f64::consts::PI).abs() + om.abs();
    assert!(
        err10 < bound(e3),
        "ours at 10 s: theta {th}, omega {om} (bound {})",
        bound(e3)
    );
    let Some(py) = python() else { return };
    validated_by_fmpy(&py, &c);

    // In fmpy: the perturbed state as an input table (Model Exchange: the inputs applied at
    // each output time, recorded with the output).
    let table = d.join("inputs.csv");
    std::fs::write(&table, inputs).unwrap();
    let code = r#"
import sys, numpy as np
from fmpy import simulate_fmu
u = np.genfromtxt(sys.argv[2], delimiter=',', names=True)
r = simulate_fmu(sys.argv[1], fmi_type='ModelExchange', start_time=0, stop_time=3.5,
                 output_interval=0.05, input=u, output=['theta', 'omega', 'tau'])
for k in ('time', 'theta', 'omega', 'tau'):
    print(repr([float(v) for v in r[k]]))
"#;
    let f = lists(&run_python(
        &py,
        code,
        &[c.to_str().unwrap(), table.to_str().unwrap()],
    ));
    assert!(f[0].len() >= 71, "fmpy's rows: {:?}", f[0]);
    let mut checked = 0;
    for (((&t, &th), &om), &u) in f[0].iter().zip(&f[1]).zip(&f[2]).zip(&f[3]) {
        let x = [th, om];
        close("perturbed (fmpy)", t, u, expected(t, &x));
        if (x[0] - x0.eval(t)[0] - dx[0]).abs() < 1e-9 {
            checked += 1;
        }
    }
    assert!(
        checked >= 71,
        "fmpy ran on the perturbed table: {checked} rows"
    );

    let code = r#"
import sys, types, numpy as np
from fmpy.ssp.simulation import simulate_ssp
P = types.SimpleNamespace
ps = P(parameters=[P(name='CPendulum.theta', value=0.1), P(name='CPendulum.omega', value=0.2)])
r = simulate_ssp(sys.argv[1], stop_time=10, step_size=0.001, parameter_set=ps)
k = int(np.searchsorted(r['time'], 3.0))
print(repr([float(r['CPendulum.theta'][0]), float(r['CPendulum.theta'][k]), float(r['CPendulum.omega'][k]),
            float(r['CPendulum.theta'][-1]), float(r['CPendulum.omega'][-1])]))
"#;
    let f = lists(&run_python(&py, code, &[ssp.to_str().unwrap()]))[0].clone();
    assert!((f[0] - 0.1).abs() < 1e-2, "fmpy starts off the plan: {f:?}");
    let e3 = (f[1] - std::f64::consts::PI).abs() + f[2].abs();
    assert!(e3 < 0.1, "fmpy's loop tracks the plan: {f:?}");
    let err10 = (f[3] - std::f64::consts::PI).abs() + f[4].abs();
    assert!(
        err10 < bound(e3),
        "fmpy at 10 s: {f:?} (bound {})",
        bound(e3)
    );
}

/// A malformed state_feedback model file (times that decrease) is refused at instantiation
/// with an error naming the file, the line and the field; `drake trajopt --export` with a
/// wrong file name fails before planning. (With `--saturate` the model file carries the
/// plan's input limits.)
#[test]
fn trajopt_controller_with_a_malformed_model_file_names_the_field() {
    let d = scratch("design_tvlqr_bad");
    let plant = fmu("CPendulum");
    let c = d.join("Tvlqr.fmu");
    drake_json(&[
        "trajopt",
        plant.to_str().unwrap(),
        "--to",
        &format!("theta={PI},omega=0"),
        "--from",
        "theta=0,omega=0",
        "--duration",
        "3",
        "--knots",
        "21",
        "--final-input",
        "tau=0",
        "--input-limits",
        "-3,3",
        "--saturate",
        "--output",
        d.join("plan.csv").to_str().unwrap(),
        "--export",
        c.to_str().unwrap(),
    ]);
    assert!(FmuSystem::new(&Fmu::open(&c).unwrap(), &FmuSystemOptions::default()).is_ok());
    // Unzip, make x0's second piece start before the first ends, zip again.
    let dir = d.join("unzipped");
    let file = std::fs::File::open(&c).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    let model = dir.join("resources/drake-model.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(
        v["model"]["input_limits"],
        serde_json::json!({"min": [-3.0], "max": [3.0]}),
        "--saturate clamps the controller to the plan's limits"
    );
    v["model"]["x0"]["t0"][1] = serde_json::json!(-1.0);
    let text = serde_json::to_string_pretty(&v).unwrap();
    let line = text.lines().position(|l| l.contains("\"x0\": {")).unwrap() + 1;
    std::fs::write(&model, text).unwrap();
    let bad = d.join("Bad.fmu");
    {
        let mut w = zip::ZipWriter::new(std::fs::File::create(&bad).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        for entry in walk(&dir) {
            let rel = entry
                .strip_prefix(&dir)
                .unwrap()
                .to_str()
                .unwrap()
                .to_string();
            w.start_file(rel, opts).unwrap();
            std::io::Write::write_all(&mut w, &std::fs::read(&entry).unwrap()).unwrap();
        }
        w.finish().unwrap();
    }
    match FmuSystem::new(&Fmu::open(&bad).unwrap(), &FmuSystemOptions::default()) {
        Ok(_) => panic!("a malformed model file was accepted"),
        Err(e) => {
            let e = e.to_string();
            assert!(
                e.contains(&format!(
                    "drake-model.json, line {line}: x0.t0: t0[1] = -1 is before t1[0]"
                )),
                "{e}"
            );
        }
    }
    let (ok, _, err) = drake(&[
        "trajopt",
        plant.to_str().unwrap(),
        "--to",
        "theta=1",
        "--duration",
        "1",
        "--output",
        d.join("p.csv").to_str().unwrap(),
        "--export",
        "c.zip",
    ]);
    assert!(!ok && err.contains("must end in .fmu"), "{err}");
    let (ok, _, err) = drake(&[
        "trajopt",
        plant.to_str().unwrap(),
        "--to",
        "theta=1",
        "--duration",
        "1",
        "--output",
        d.join("p.csv").to_str().unwrap(),
        "--q",
        "1,1",
    ]);
    assert!(!ok && err.contains("give --export FILE.fmu"), "{err}");
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
