//! The analysis commands (`drake fixed-point`, `linearize`, `stability`, `roa`,
//! `limit-cycle`, `funnel`) on FMUs exported by `drake export` (FMI 2.0 and 3.0) and on FMUs
//! written in C for these tests (`tests/fixtures/fmus`: `Cubic` with directional derivatives,
//! `VanDerPol` without, `KickedBall` with an event; `tests/fixtures/fmus3/StateSpace3`, FMI
//! 3.0 arrays), checked against analytic values, scipy (eigenvalues,
//! Lyapunov equations, a long `solve_ivp` run for the Van der Pol period and the divergence
//! integral for its Floquet multiplier, simulations from inside the verified region) and the
//! native systems; and the errors of unknown names, malformed FMUs and models without a fixed
//! point.
//!
//! Tolerances: Newton solves to a residual of 1e-10 (so states to about 1e-10 where the
//! Jacobian is of order one); Jacobians through directional derivatives are exact up to
//! rounding, Ridders' differences accurate to about 1e-9 relative; the limit cycles are
//! integrated at 1e-12 and closed to 1e-9; the regions of attraction bisect to a relative
//! 1e-5 (a Taylor approximation by differences adds about 1e-6).

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use std::path::Path;

use serde_json::Value;
use support::{drake, drake_json, export, fmu, python, run_python, scratch, Table};

/// Runs `drake args`, which must fail; returns its message.
fn failure(args: &[&str]) -> String {
    let (ok, out, err) = drake(args);
    assert!(!ok, "drake {} should fail:\n{out}", args.join(" "));
    err
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A JSON matrix (list of rows).
fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(num).collect())
        .collect()
}

/// The value of state `name` in a result with `"states"` and `"x"` (or `"x0"`).
fn state(v: &Value, key: &str, name: &str) -> f64 {
    let k = v["states"]
        .as_array()
        .unwrap()
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name} in {v}"));
    num(&v[key][k])
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tolerance {tol})");
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn is_png(p: &Path) -> bool {
    std::fs::read(p).is_ok_and(|b| b.starts_with(b"\x89PNG"))
}

/// The cubic xdot = -x + x^3 exported by drake (FMI 2.0 and FMI 3.0, so that both
/// directional-derivative functions are called): its equilibria, linearization, stability and
/// region of attraction |x| < 1.
#[test]
fn every_command_on_the_exported_cubic_in_both_fmi_versions() {
    let dir = scratch("analysis-cubic");
    for version in ["2", "3"] {
        let out = dir.join(format!("fmi{version}"));
        std::fs::create_dir_all(&out).unwrap();
        let f = export(&out, &["SimpleCT", "--fmi-version", version]);
        let f = path(&f);
        for (guess, root) in [("-0.8", -1.0), ("0.2", 0.0), ("1.4", 1.0)] {
            let fp = drake_json(&["fixed-point", f, "--guess", &format!("x={guess}")]);
            close(state(&fp, "x", "x"), root, 1e-9, "cubic fixed point");
            assert!(num(&fp["residual"]) <= 1e-10);
        }
        // A = -1 + 3 x^2 = 2 at x = 1, through the FMU's directional derivatives.
        let lin = drake_json(&["linearize", f, "--at", "x=1", "--method", "exact"]);
        assert_eq!(lin["method"], "exact", "FMI {version}");
        assert_eq!(lin["states"], serde_json::json!(["x"]));
        close(matrix(&lin["A"])[0][0], 2.0, 1e-8, "A of the cubic at 1");
        assert_eq!(
            lin["held_states"],
            serde_json::json!(["timeEventDefined", "nextEventTime"])
        );
        let st = drake_json(&["stability", f, "--at", "x=0"]);
        assert_eq!(st["verdict"], "asymptotically_stable");
        close(num(&st["eigenvalues"][0][0]), -1.0, 1e-8, "eigenvalue at 0");
        // -2 P = -1.
        close(matrix(&st["P"])[0][0], 0.5, 1e-8, "Lyapunov P at 0");
        let st = drake_json(&["stability", f, "--at", "x=1"]);
        assert_eq!(st["verdict"], "unstable");
        let png = out.join("roa.png");
        let roa = drake_json(&["roa", f, "--at", "x=0", "--plot", path(&png)]);
        assert_eq!(roa["from_taylor"], true);
        // V = P x^2 < level: |x| < sqrt(level / P), the true region |x| < 1 to 1e-3.
        let p = matrix(&roa["P"])[0][0];
        close((num(&roa["level"]) / p).sqrt(), 1.0, 1e-3, "cubic region");
        assert!(is_png(&png));
    }
}

/// The exported pendulum with a parameter changed: `A`, `B` against the closed form
/// (`m l^2 thetadot' = u - b thetadot - m g l sin theta`), by the FMU's directional
/// derivatives and by differences.
#[test]
fn linearize_the_exported_pendulum_with_a_parameter() {
    let dir = scratch("analysis-pendulum");
    let f = export(&dir, &["Pendulum"]);
    let f = path(&f);
    let (m, l, b, g) = (1.0, 1.0, 0.1, 9.81);
    let theta: f64 = 2.5;
    for method in ["exact", "ridders"] {
        let lin = drake_json(&[
            "linearize",
            f,
            "--param",
            "l=1",
            "--at",
            &format!("state.theta={theta},state.thetadot=0.3"),
            "--method",
            method,
        ]);
        assert_eq!(lin["method"], method);
        let a = matrix(&lin["A"]);
        let bm = matrix(&lin["B"]);
        let tol = if method == "exact" { 1e-8 } else { 1e-7 };
        let ml2 = m * l * l;
        let expect_a = [[0.0, 1.0], [-g / l * theta.cos(), -b / ml2]];
        for i in 0..2 {
            for j in 0..2 {
                close(
                    a[i][j],
                    expect_a[i][j],
                    tol,
                    &format!("A[{i}][{j}] ({method})"),
                );
            }
        }
        close(bm[0][0], 0.0, tol, "B[0]");
        close(bm[1][0], 1.0 / ml2, tol, "B[1]");
    }
    // Upright is an equilibrium, checked on request; theta = 1 is not.
    let lin = drake_json(&[
        "linearize",
        f,
        "--at",
        &format!("state.theta={}", std::f64::consts::PI),
        "--check-equilibrium",
        "1e-9",
    ]);
    close(matrix(&lin["A"])[1][0], 9.81 / 0.5, 1e-8, "upright A[1][0]");
    let e = failure(&[
        "linearize",
        f,
        "--at",
        "state.theta=1",
        "--check-equilibrium",
        "1e-9",
    ]);
    // The residual g / l sin(1) of thetadot' at rest.
    let r = 9.81 / 0.5 * 1f64.sin();
    assert!(e.contains("not an equilibrium"), "{e}");
    let reported: f64 = e
        .split("best residual ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no residual in: {e}"));
    close(
        reported,
        r,
        1e-9 * r,
        "residual of a point at rest at theta = 1",
    );
}

/// The exported Van der Pol (a polynomial model, mu = 0.5): its limit cycle's period against
/// a long scipy run.
#[test]
fn limit_cycle_of_the_exported_van_der_pol() {
    // scipy's periods (a few seconds of Python each) on threads while drake works.
    let scipy = python().map(|py| {
        (
            py.clone(),
            scipy_vdp_period_async(&py, 0.5, 0.0),
            scipy_vdp_period_async(&py, 0.5, 0.3),
        )
    });
    let dir = scratch("analysis-vdp-export");
    let model = support::workspace().join("examples/models/VanDerPol.json");
    let f = export(&dir, &["--polynomial", path(&model)]);
    let png = dir.join("cycle.png");
    let lc = drake_json(&[
        "limit-cycle",
        path(&f),
        "--guess",
        "x=2,v=0",
        "--plot",
        path(&png),
    ]);
    assert_eq!(lc["stable"], true);
    assert!(is_png(&png));
    let scipy = scipy.map(|(py, zero, with_input)| (py, join(zero), with_input));
    if let Some((_, zero, _)) = &scipy {
        close(
            num(&lc["period"]),
            *zero,
            1e-7,
            "Van der Pol (mu = 0.5) period",
        );
    }
    // Under a constant input u = 0.3 (the cycle moves around the equilibrium x = u): the
    // period against scipy's with the same input, the plot drawn with the input held.
    let png = dir.join("cycle_u.png");
    let lc = drake_json(&[
        "limit-cycle",
        path(&f),
        "--input",
        "u=0.3",
        "--guess",
        "x=2,v=0",
        "--plot",
        path(&png),
    ]);
    assert_eq!(lc["stable"], true);
    assert!(is_png(&png));
    // The funnel's nominal under the same input.
    let fun = drake_json(&[
        "funnel",
        path(&f),
        "--input",
        "u=0.3",
        "--from",
        "x=2,v=0",
        "--duration",
        "1",
        "--final-level",
        "0.05",
    ]);
    let times: Vec<f64> = fun["times"].as_array().unwrap().iter().map(num).collect();
    let nominal = matrix(&fun["nominal"]);
    if let Some((py, zero, with_input)) = scipy {
        let period = join(with_input);
        assert!((period - zero).abs() > 1e-4, "the input changes the period");
        close(num(&lc["period"]), period, 1e-7, "period under u = 0.3");
        let code = r#"
import sys
from scipy.integrate import solve_ivp
ts = [float(t) for t in sys.argv[1].split(',')]
f = lambda t, y: [y[1], -y[0] + 0.5 * (1 - y[0]**2) * y[1] + 0.3]
r = solve_ivp(f, (ts[0], ts[-1]), [2.0, 0.0], method='DOP853', rtol=1e-12, atol=1e-12, t_eval=ts)
print(repr([list(map(float, r.y[:, k])) for k in range(len(ts))]))
"#;
        let arg: Vec<String> = times.iter().map(|t| t.to_string()).collect();
        let want: Vec<Vec<f64>> =
            serde_json::from_str(run_python(&py, code, &[&arg.join(",")]).trim()).unwrap();
        for (k, (a, b)) in nominal.iter().zip(&want).enumerate() {
            for i in 0..2 {
                close(
                    a[i],
                    b[i],
                    1e-7,
                    &format!("funnel nominal under u at knot {k}"),
                );
            }
        }
    }
}

/// [`scipy_vdp_period`] on a thread.
fn scipy_vdp_period_async(py: &Path, mu: f64, u: f64) -> std::thread::JoinHandle<f64> {
    let py = py.to_path_buf();
    std::thread::spawn(move || scipy_vdp_period(&py, mu, u))
}

/// The result of a thread (its panic, if it panicked).
fn join<T>(h: std::thread::JoinHandle<T>) -> T {
    h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
}

/// The Van der Pol period from a long scipy run: the spacing of the last downward crossings
/// of v = 0 with x > 0 after the transient.
fn scipy_vdp_period(py: &Path, mu: f64, u: f64) -> f64 {
    let code = r#"
import sys
from scipy.integrate import solve_ivp
mu, u = float(sys.argv[1]), float(sys.argv[2])
def f(t, y): return [y[1], mu * (1 - y[0]**2) * y[1] - y[0] + u]
def ev(t, y): return y[1]
ev.direction = -1
r = solve_ivp(f, (0, 400), [2.0, 0.0], method='DOP853', rtol=1e-12, atol=1e-12, events=ev)
t = [s for s, y in zip(r.t_events[0], r.y_events[0]) if y[0] > u]
print(repr(float(t[-1] - t[-2])))
"#;
    run_python(py, code, &[&mu.to_string(), &u.to_string()])
        .trim()
        .parse()
        .unwrap()
}

/// The C cubic der(x) = -a x + x^3 + u with exact directional derivatives: fixed points with
/// an input, with a state held and the input solved for; the exact Jacobian; the region
/// |x| < sqrt(a) for a = 4.
#[test]
fn every_command_on_the_c_cubic() {
    let f = fmu("Cubic");
    let f = path(&f);
    // -x + x^3 + u = 0 at x = 0.5 for u = 0.375.
    let fp = drake_json(&["fixed-point", f, "--input", "u=0.375", "--guess", "x=0.4"]);
    close(state(&fp, "x", "x"), 0.5, 1e-9, "fixed point with an input");
    let fp = drake_json(&[
        "fixed-point",
        f,
        "--hold",
        "x",
        "--free-input",
        "u",
        "--guess",
        "x=0.5",
    ]);
    close(num(&fp["u"][0]), 0.375, 1e-9, "input solved for");
    close(state(&fp, "x", "x"), 0.5, 0.0, "held state");
    let lin = drake_json(&[
        "linearize",
        f,
        "--input",
        "u=0.375",
        "--at",
        "x=0.5",
        "--method",
        "exact",
    ]);
    assert_eq!(lin["method"], "exact");
    assert_eq!(lin["outputs"], serde_json::json!(["y"]));
    for (key, value) in [("A", -0.25), ("B", 1.0), ("C", 1.0), ("D", 0.0)] {
        close(matrix(&lin[key])[0][0], value, 1e-14, key);
    }
    close(num(&lin["residual"]), 0.0, 1e-14, "equilibrium residual");
    let st = drake_json(&["stability", f, "--param", "a=4", "--at", "x=2"]);
    assert_eq!(st["verdict"], "unstable");
    close(
        num(&st["eigenvalues"][0][0]),
        8.0,
        1e-12,
        "eigenvalue -a + 3 a",
    );
    // Without --at, the fixed point nearest the initial state x = 0.5 is 0.
    let dir = scratch("analysis-c-cubic");
    let png = dir.join("roa.png");
    let roa = drake_json(&["roa", f, "--param", "a=4", "--plot", path(&png)]);
    close(num(&roa["x0"][0]), 0.0, 1e-9, "fixed point of the region");
    let p = matrix(&roa["P"])[0][0];
    close(
        (num(&roa["level"]) / p).sqrt(),
        2.0,
        2e-3,
        "region |x| < sqrt(a)",
    );
    assert!(is_png(&png));
}

/// The SDP solver's BLAS/LAPACK load on the first SDP (core/lazy-blas): when the library
/// cannot be opened (`DRAKE_LAPACK_LIBRARY` naming a missing file), `drake roa` on the
/// reversed C Van der Pol (whose SOS program has a PSD block of size 3) fails with a message
/// naming the library, exit status 1, not an abort; `drake --version` never loads them.
#[test]
fn a_missing_blas_library_is_an_error_not_a_crash() {
    let f = fmu("VanDerPol");
    let out = std::process::Command::new(support::drake_bin())
        .args(["roa", path(&f), "--at", "x=0,v=0", "--param", "s=-1"])
        .env("DRAKE_LAPACK_LIBRARY", "/nonexistent/liblapack.so.3")
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("BLAS/LAPACK for the SDP solver not found")
            && err.contains("/nonexistent/liblapack.so.3"),
        "{err}"
    );
    let out = std::process::Command::new(support::drake_bin())
        .arg("--version")
        .env("DRAKE_LAPACK_LIBRARY", "/nonexistent/liblapack.so.3")
        .output()
        .unwrap();
    assert!(out.status.success());
}

/// The C Van der Pol (no directional derivatives: Ridders' differences): the limit cycle's
/// period against scipy and its nontrivial Floquet multiplier against the exponential of the
/// divergence integral over one period; in reverse time, the stability of the origin against
/// scipy's eigenvalues and Lyapunov solution, and its region of attraction against the
/// native system's and confirmed by scipy simulations from inside it.
#[test]
fn every_command_on_the_c_van_der_pol() {
    // scipy's period on a thread while drake works.
    let scipy = python().map(|py| (py.clone(), scipy_vdp_period_async(&py, 1.0, 0.0)));
    let f = fmu("VanDerPol");
    let f = path(&f);
    let fp = drake_json(&["fixed-point", f, "--guess", "x=0.3,v=-0.2"]);
    close(
        state(&fp, "x", "x").abs() + state(&fp, "x", "v").abs(),
        0.0,
        1e-9,
        "origin",
    );
    let lc = drake_json(&["limit-cycle", f, "--guess", "x=2,v=0"]);
    assert_eq!(lc["stable"], true);
    let k = lc["trivial_multiplier"].as_u64().unwrap() as usize;
    close(
        num(&lc["floquet_multipliers"][k][0]),
        1.0,
        1e-6,
        "trivial multiplier",
    );
    let other = &lc["floquet_multipliers"][1 - k];
    close(num(&other[1]), 0.0, 1e-12, "real multiplier");
    let rev = ["--param", "s=-1"];
    let mut args = vec!["stability", f, "--at", "x=0,v=0"];
    args.extend(rev);
    let st = drake_json(&args);
    assert_eq!(st["verdict"], "asymptotically_stable");
    let mut args = vec!["roa", f, "--at", "x=0,v=0"];
    args.extend(rev);
    let roa = drake_json(&args);
    assert_eq!(roa["from_taylor"], true);
    // The native reversed Van der Pol is polynomial: its certificate is exact; the FMU's
    // Taylor approximation by differences gives the same level.
    let native = drake_core::analysis::roa::region_of_attraction(
        &drake_examples::VanDerPol::reversed(1.0).system(),
        &[0.0, 0.0],
        &[],
        &Default::default(),
    )
    .unwrap();
    let level = num(&roa["level"]);
    close(
        level,
        native.level,
        1e-4 * native.level,
        "level against the native system",
    );
    // With V searched (degree 6), the verified ball around the origin grows past the
    // quadratic's (sqrt(level / max eig P)) and stays inside the unstable cycle (which
    // crosses the x axis near 2.0).
    let pm = matrix(&roa["P"]);
    let (a, b, c) = (pm[0][0], pm[0][1], pm[1][1]);
    let eig_max = 0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let radius0 = (level / eig_max).sqrt();
    let mut args = vec!["roa", f, "--at", "x=0,v=0", "--degree", "6"];
    args.extend(rev);
    let searched = drake_json(&args);
    let radius = num(&searched["inscribed_radius"]);
    assert!(
        radius > 1.1 * radius0 && radius < 2.0,
        "searched ball {radius} vs quadratic {radius0}"
    );
    assert!(searched["search_iterations"].as_u64().unwrap() >= 1);
    let Some((py, period)) = scipy else { return };
    // Period and multiplier.
    let period = join(period);
    close(
        num(&lc["period"]),
        period,
        1e-7,
        "Van der Pol (mu = 1) period",
    );
    let x0 = [state(&lc, "x0", "x"), state(&lc, "x0", "v")];
    let code = r#"
import sys
from math import exp
from scipy.integrate import solve_ivp
x, v, T = map(float, sys.argv[1:4])
def f(t, y): return [y[1], (1 - y[0]**2) * y[1] - y[0], 1 - y[0]**2]
r = solve_ivp(f, (0, T), [x, v, 0.0], method='DOP853', rtol=1e-12, atol=1e-14)
print(repr(exp(r.y[2, -1])))
"#;
    let t = num(&lc["period"]).to_string();
    let m: f64 = run_python(&py, code, &[&x0[0].to_string(), &x0[1].to_string(), &t])
        .trim()
        .parse()
        .unwrap();
    close(
        num(&other[0]),
        m,
        1e-4 * m,
        "Floquet multiplier against exp(int div f)",
    );
    // Eigenvalues and P against scipy: A = [[0, -1], [1, -1]] (reverse time, mu = 1).
    let a = matrix(&st["linearization"]["A"]);
    let p = matrix(&st["P"]);
    let code = r#"
import sys, json
import numpy as np
from scipy.linalg import solve_continuous_lyapunov
A = np.array(json.loads(sys.argv[1]))
e = sorted(np.linalg.eigvals(A), key=lambda z: (-z.real, -z.imag))
P = solve_continuous_lyapunov(A.T, -np.eye(2))
print(json.dumps({"A": [[0, -1], [1, -1]], "eig": [[z.real, z.imag] for z in e], "P": P.tolist()}))
"#;
    let r: Value = serde_json::from_str(&run_python(
        &py,
        code,
        &[&serde_json::to_string(&a).unwrap()],
    ))
    .unwrap();
    for i in 0..2 {
        for j in 0..2 {
            close(
                a[i][j],
                num(&r["A"][i][j]),
                1e-8,
                "A of reversed Van der Pol",
            );
            close(p[i][j], num(&r["P"][i][j]), 1e-8, "P against scipy");
        }
        let mut ours: Vec<[f64; 2]> = (0..2)
            .map(|k| [num(&st["eigenvalues"][k][0]), num(&st["eigenvalues"][k][1])])
            .collect();
        ours.sort_by(|x, y| y[0].total_cmp(&x[0]).then(y[1].total_cmp(&x[1])));
        close(ours[i][0], num(&r["eig"][i][0]), 1e-8, "eigenvalue (re)");
        close(ours[i][1], num(&r["eig"][i][1]), 1e-8, "eigenvalue (im)");
    }
    // Starts just inside the verified region's boundary (V = 0.99 level along 16 directions)
    // converge to the origin in reverse-time simulations.
    let pv = matrix(&roa["P"]);
    let starts: Vec<[f64; 2]> = (0..16)
        .map(|k| {
            let th = std::f64::consts::PI * k as f64 / 8.0;
            let d = [th.cos(), th.sin()];
            let q = pv[0][0] * d[0] * d[0] + 2.0 * pv[0][1] * d[0] * d[1] + pv[1][1] * d[1] * d[1];
            let s = (0.99 * level / q).sqrt();
            [s * d[0], s * d[1]]
        })
        .collect();
    let code = r#"
import sys, json
from scipy.integrate import solve_ivp
out = []
for x, v in json.loads(sys.argv[1]):
    r = solve_ivp(lambda t, y: [-y[1], -((1 - y[0]**2) * y[1] - y[0])], (0, 30), [x, v], rtol=1e-10, atol=1e-12)
    out.append(max(abs(r.y[0, -1]), abs(r.y[1, -1])))
print(json.dumps(out))
"#;
    let ends: Vec<f64> = serde_json::from_str(&run_python(
        &py,
        code,
        &[&serde_json::to_string(&starts).unwrap()],
    ))
    .unwrap();
    for (s, e) in starts.iter().zip(&ends) {
        assert!(
            *e < 1e-4,
            "reverse-time start {s:?} inside the region ends at {e}"
        );
    }
}

/// The C kicked ball (v := -e v + c at each impact): the cycle through the guard, against its
/// closed form (launch speed c / (1 - e), period 2 v* / g, multiplier e), confirmed by a
/// simulation in which the ball settles onto it.
#[test]
fn hybrid_cycle_of_the_c_kicked_ball() {
    let f = fmu("KickedBall");
    let f = path(&f);
    let (g, e, c) = (9.81, 0.8, 1.0);
    let v_star = c / (1.0 - e);
    let dir = scratch("analysis-ball");
    let png = dir.join("ball.png");
    let lc = drake_json(&[
        "limit-cycle",
        f,
        "--guess",
        "h=0,v=4",
        "--guard-event",
        "--plot",
        path(&png),
    ]);
    assert!(is_png(&png));
    assert_eq!(lc["section"], serde_json::json!({"event": 0}));
    // The finder stops at a residual |P(x) - x| <= 1e-9 (its default --tolerance); with the
    // return map's multiplier e that leaves x within 1e-9 / (1 - e) of the fixed point, and
    // the period (2 v / g) within 2 / g of that.
    let v_tol = 1e-9 / (1.0 - e);
    close(
        num(&lc["period"]),
        2.0 * v_star / g,
        2.0 / g * v_tol,
        "period",
    );
    close(state(&lc, "x0", "v"), v_star, v_tol, "launch speed");
    assert_eq!(lc["stable"], true);
    close(num(&lc["spectral_radius"]), e, 1e-6, "multiplier e");
    // The other multiplier is exactly 0 to rounding: the reset puts h on the ground, so the
    // map forgets h (a start perturbed below the ground must not count as a return).
    let k = lc["trivial_multiplier"].as_u64().unwrap() as usize;
    let triv = &lc["floquet_multipliers"][k];
    assert!(
        num(&triv[0]).hypot(num(&triv[1])) < 1e-9,
        "trivial multiplier {triv}: {lc}"
    );
    // A simulation from rest at h = 1 settles onto the cycle: apex v*^2 / (2 g).
    let csv = dir.join("ball.csv");
    let (ok, out, err) = drake(&[
        "simulate",
        f,
        "--interface",
        "me",
        "--stop-time",
        "60",
        "--step-size",
        "0.001",
        "--output",
        path(&csv),
        "--no-progress",
    ]);
    assert!(ok, "{out}\n{err}");
    let t = Table::read(&csv);
    let (time, h) = (t.column("time"), t.column("h"));
    let apex = time
        .iter()
        .zip(&h)
        .filter(|(s, _)| **s > 55.0)
        .map(|(_, h)| *h)
        .fold(f64::MIN, f64::max);
    close(
        apex,
        v_star * v_star / (2.0 * g),
        1e-4,
        "apex of the settled ball",
    );
    // The guard must exist.
    let msg = failure(&["limit-cycle", f, "--guess", "h=0,v=4", "--guard-event", "7"]);
    assert!(msg.contains("--guard-event 7"), "{msg}");
}

/// Errors: unknown names (each list names the flag, the name and the known names), a
/// malformed FMU, an unknown model, and a model without a fixed point (the best residual).
#[test]
fn errors_name_what_is_wrong() {
    let f = fmu("Cubic");
    let f = path(&f);
    let e = failure(&["linearize", f, "--at", "q=1"]);
    assert!(
        e.contains("--at q") && e.contains("no state 'q'") && e.contains("x"),
        "{e}"
    );
    let e = failure(&["fixed-point", f, "--input", "w=1"]);
    assert!(
        e.contains("no input 'w'") && e.contains("(its inputs: u)"),
        "{e}"
    );
    let e = failure(&["roa", f, "--param", "k=1"]);
    assert!(
        e.contains("no parameter 'k'") && e.contains("(its parameters: a)"),
        "{e}"
    );
    let e = failure(&["fixed-point", f, "--guess", "x=abc"]);
    assert!(
        e.contains("--guess x=abc") && e.contains("not a finite number"),
        "{e}"
    );
    let e = failure(&["stability", f, "--at", "x"]);
    assert!(e.contains("expected NAME=VALUE"), "{e}");
    let dir = scratch("analysis-errors");
    let bad = dir.join("Broken.fmu");
    std::fs::write(&bad, b"not a zip archive").unwrap();
    let e = failure(&["linearize", path(&bad), "--at", "x=0"]);
    assert!(e.contains("Broken.fmu") && e.contains("zip"), "{e}");
    let e = failure(&["fixed-point", "NoSuchModel"]);
    assert!(
        e.contains("neither an FMU file nor an example") && e.contains("SimpleCT"),
        "{e}"
    );
    // der(v) = -g everywhere: no fixed point; the best residual is g.
    let ball = fmu("KickedBall");
    let e = failure(&["fixed-point", path(&ball)]);
    assert!(
        e.contains("no fixed point found") && e.contains("best residual 9.81"),
        "{e}"
    );
}

/// The funnel around a Van der Pol trajectory of the C FMU (2 s from (2, 0), rho(2) = 0.05):
/// its levels against the native (polynomial, exact) system's, and simulations from its
/// initial boundary stay inside it at every sample time.
#[test]
fn funnel_of_the_c_van_der_pol() {
    use drake_core::analysis::funnel::{funnel, FunnelOptions};
    let f = fmu("VanDerPol");
    let dir = scratch("analysis-funnel");
    let png = dir.join("tube.png");
    let fun = drake_json(&[
        "funnel",
        path(&f),
        "--from",
        "x=2,v=0",
        "--duration",
        "2",
        "--final-level",
        "0.05",
        "--plot",
        path(&png),
    ]);
    assert!(is_png(&png));
    assert_eq!(fun["from_taylor"], true);
    let levels: Vec<f64> = fun["levels"].as_array().unwrap().iter().map(num).collect();
    let times: Vec<f64> = fun["times"].as_array().unwrap().iter().map(num).collect();
    let s: Vec<Vec<Vec<f64>>> = fun["S"].as_array().unwrap().iter().map(matrix).collect();
    let nominal: Vec<Vec<f64>> = matrix(&fun["nominal"]);
    close(levels[levels.len() - 1], 0.05, 1e-12, "final level");
    let sys = drake_examples::VanDerPol::new(1.0).system();
    let so = drake_core::SimulationOptions::with_tolerance(1e-10);
    let nom = drake_core::simulate(&sys, (0.0, 2.0), Some(&[2.0, 0.0]), &so)
        .unwrap()
        .state;
    let native = funnel(
        &sys,
        &nom,
        None,
        &FunnelOptions {
            final_level: 0.05,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(native.levels.len(), levels.len());
    for (k, (a, b)) in levels.iter().zip(&native.levels).enumerate() {
        // Both bisect to a relative 1e-3.
        close(
            *a,
            *b,
            3e-3 * b,
            &format!("level {k} against the native system"),
        );
    }
    let v = |k: usize, x: &[f64]| {
        let d = [x[0] - nominal[k][0], x[1] - nominal[k][1]];
        let m = &s[k];
        d[0] * (m[0][0] * d[0] + m[0][1] * d[1]) + d[1] * (m[1][0] * d[0] + m[1][1] * d[1])
    };
    for j in 0..8 {
        let th = std::f64::consts::PI * j as f64 / 4.0;
        let dir = [th.cos(), th.sin()];
        let scale =
            (0.95 * levels[0] / v(0, &[nominal[0][0] + dir[0], nominal[0][1] + dir[1]])).sqrt();
        let x0 = [
            nominal[0][0] + scale * dir[0],
            nominal[0][1] + scale * dir[1],
        ];
        let run = drake_core::simulate(&sys, (0.0, 2.0), Some(&x0), &so).unwrap();
        for (k, &t) in times.iter().enumerate() {
            let x = run.state.eval(t);
            assert!(
                v(k, &x) <= levels[k] * (1.0 + 1e-3),
                "start {x0:?} leaves the funnel at t = {t}: V = {} > rho = {}",
                v(k, &x),
                levels[k]
            );
        }
    }
}

/// The FMI 3.0 C state-space FMU (array variables, addressed by element names; no
/// directional derivatives: Ridders' differences): a parameter element changed, the fixed
/// point under an input, the linearization equal to the parameter arrays, and the
/// eigenvalues of the closed form.
#[test]
fn fmi3_c_state_space_by_element_names() {
    let f = support::fmu3("StateSpace3");
    let f = path(&f);
    // A = [[0, 1], [-3, -0.5]] (A[3] is row 2, column 1), B = [[0, 0], [1, 0]], C = I, D = 0.
    let p = ["--param", "A[3]=-3", "--input", "u[1]=0.5"];
    let mut args = vec!["fixed-point", f];
    args.extend(p);
    let fp = drake_json(&args);
    close(state(&fp, "x", "x[1]"), 0.5 / 3.0, 1e-10, "x[1] = u[1] / 3");
    close(state(&fp, "x", "x[2]"), 0.0, 1e-10, "x[2]");
    let mut args = vec!["stability", f, "--at", "x[1]=0.1,x[2]=-0.2"];
    args.extend(p);
    let st = drake_json(&args);
    let lin = &st["linearization"];
    assert_eq!(lin["method"], "ridders");
    assert_eq!(lin["inputs"], serde_json::json!(["u[1]", "u[2]"]));
    let expect = [
        ("A", [[0.0, 1.0], [-3.0, -0.5]]),
        ("B", [[0.0, 0.0], [1.0, 0.0]]),
        ("C", [[1.0, 0.0], [0.0, 1.0]]),
        ("D", [[0.0, 0.0], [0.0, 0.0]]),
    ];
    for (key, m) in expect {
        let got = matrix(&lin[key]);
        for i in 0..2 {
            for j in 0..2 {
                close(got[i][j], m[i][j], 1e-9, &format!("{key}[{i}][{j}]"));
            }
        }
    }
    // lambda = -1/4 +- i sqrt(3 - 1/16).
    assert_eq!(st["verdict"], "asymptotically_stable");
    let im = (3.0f64 - 1.0 / 16.0).sqrt();
    for k in 0..2 {
        close(num(&st["eigenvalues"][k][0]), -0.25, 1e-9, "Re lambda");
        close(num(&st["eigenvalues"][k][1]).abs(), im, 1e-9, "Im lambda");
    }
}
