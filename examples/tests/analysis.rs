//! The analysis tools against independent references computed in the test: pydrake's
//! MultibodyPlant linearization of the URDF plants, scipy's eigenvalues and Lyapunov
//! solvers, scipy's long integrations of the Van der Pol oscillator, simulation.
//!
//! The Python side runs in the harness of `scripts/python-env.sh` (`$DRAKE_PYTHON`, else
//! `target/pyenv/bin/python`); without it the cross-tool parts are skipped with a note, and
//! in CI (`scripts/test.sh` sets `DRAKE_PYTHON`) a missing interpreter is a failure.

use drake_core::analysis::linearization::{linearize, DerivativeMethod, LinearizeOptions};
use drake_core::analysis::lyapunov::{solve_continuous_lyapunov, solve_discrete_lyapunov};
use drake_core::analysis::schur::eigenvalues;
use drake_core::analysis::stability::{stability, Verdict};
use drake_core::multibody::RigidBodyPlant;
use nalgebra::{Complex, DMatrix};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The harness's Python, or `None` (with a note) when it is not installed.
fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("DRAKE_PYTHON") {
        let p = PathBuf::from(p);
        assert!(p.exists(), "DRAKE_PYTHON={} does not exist", p.display());
        return Some(p);
    }
    let p = workspace().join("target/pyenv/bin/python");
    if p.exists() {
        Some(p)
    } else {
        eprintln!("note: no Python harness (scripts/python-env.sh); skipping the reference part");
        None
    }
}

/// Runs `code` with `input` on its standard input and parses its stdout as JSON.
fn run_python(python: &Path, code: &str, input: &str) -> Value {
    use std::io::Write;
    let mut child = Command::new(python)
        .arg("-c")
        .arg(code)
        .current_dir(workspace())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("running python");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().expect("python output");
    assert!(
        out.status.success(),
        "python failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON from python")
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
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
    let (m, n) = (rows.len(), rows.first().map_or(0, |r| r.len()));
    DMatrix::from_fn(m, n, |i, j| rows[i][j])
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::from(
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
    )
}

const PYDRAKE_LINEARIZE: &str = r#"
import json, sys
import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.primitives import FirstOrderTaylorApproximation
args = json.load(sys.stdin)
out = []
for case in args:
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(case["urdf"])
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.get_actuation_input_port().FixValue(ctx, np.array(case["u"]))
    plant.SetPositionsAndVelocities(ctx, np.array(case["x"]))
    lin = FirstOrderTaylorApproximation(
        plant, ctx,
        input_port_index=plant.get_actuation_input_port().get_index(),
        output_port_index=plant.get_state_output_port().get_index())
    out.append({"names": plant.GetStateNames(), "A": lin.A().tolist(), "B": lin.B().tolist(),
                "C": lin.C().tolist(), "D": lin.D().tolist(), "f0": lin.f0().tolist()})
print(json.dumps(out))
"#;

/// The URDF pendulum and acrobot linearized by Ridders' differences (our plant has no
/// analytic Jacobian) match pydrake's MultibodyPlant linearization (autodiff) at general
/// states and inputs and at the upright equilibria.
#[test]
fn urdf_plants_linearize_like_pydrake() {
    let cases: Vec<(&str, Vec<f64>, Vec<f64>)> = vec![
        ("Pendulum", vec![0.5, -0.3], vec![0.2]),
        ("Pendulum", vec![std::f64::consts::PI, 0.0], vec![0.0]),
        ("Acrobot", vec![0.5, -0.3, 0.2, 0.7], vec![0.3]),
        (
            "Acrobot",
            vec![std::f64::consts::PI, 0.0, 0.0, 0.0],
            vec![0.0],
        ),
    ];
    let mut ours = Vec::new();
    for (name, x, u) in &cases {
        let path = workspace().join(format!("examples/urdf/{name}.urdf"));
        let plant = RigidBodyPlant::from_urdf_file(&path).unwrap();
        let lin = linearize(&plant, x, u, &LinearizeOptions::default()).unwrap();
        assert_eq!(lin.method, DerivativeMethod::Ridders);
        assert!(lin.error_estimate < 1e-8, "{name}: {}", lin.error_estimate);
        ours.push((path, lin));
    }
    // The upright acrobot is an equilibrium, and an unstable one.
    let acrobot = RigidBodyPlant::from_urdf_file(workspace().join("examples/urdf/Acrobot.urdf"));
    let checked = LinearizeOptions {
        equilibrium_tolerance: Some(1e-9),
        ..Default::default()
    };
    let s = stability(&acrobot.unwrap(), &cases[3].1, &cases[3].2, &checked).unwrap();
    assert_eq!(s.verdict, Verdict::Unstable);

    let Some(py) = python() else { return };
    let arg = Value::from(
        cases
            .iter()
            .zip(&ours)
            .map(|((_, x, u), (path, _))| {
                serde_json::json!({"urdf": path.to_str().unwrap(), "x": x, "u": u})
            })
            .collect::<Vec<_>>(),
    );
    let theirs = run_python(&py, PYDRAKE_LINEARIZE, &arg.to_string());
    for (k, ((name, _, _), (_, lin))) in cases.iter().zip(&ours).enumerate() {
        let t = &theirs[k];
        for (key, m) in [("A", &lin.a), ("B", &lin.b), ("C", &lin.c), ("D", &lin.d)] {
            let r = matrix(&t[key]);
            assert_eq!(r.shape(), m.shape(), "{name} {key}");
            let err = (m - &r).amax();
            // Ridders' differences are good to ~1e-10 here; pydrake's autodiff is exact.
            assert!(
                err < 1e-8,
                "{name} case {k}: {key} differs by {err:e}\n{m}\n{r}"
            );
        }
        // pydrake's affine term is f0 = f(x, u) - A x - B u.
        let f0 = nalgebra::DVector::from_iterator(
            lin.f.len(),
            t["f0"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap()),
        );
        let x = nalgebra::DVector::from_column_slice(&lin.x);
        let u = nalgebra::DVector::from_column_slice(&lin.u);
        let f = f0 + matrix(&t["A"]) * x + matrix(&t["B"]) * u;
        for (a, b) in lin.f.iter().zip(f.iter()) {
            assert!((a - b).abs() < 1e-10, "{name}: f {a} vs {b}");
        }
    }
    // Pydrake's names end in the joint names in our order.
    let names = theirs[2]["names"].as_array().unwrap();
    assert!(names[0].as_str().unwrap().contains(&ours[2].1.states[0]));
}

const SCIPY_LYAPUNOV: &str = r#"
import json, sys
import numpy as np
import scipy.linalg as sl
out = []
for case in json.load(sys.stdin):
    a, q = np.array(case["A"]), np.array(case["Q"])
    ad = a / case["scale"]
    ev = np.linalg.eigvals(a)
    out.append({
        # Our A^T X + X A + Q = 0 is scipy's a X + X a^T = q with a = A^T, q = -Q.
        "Xc": sl.solve_continuous_lyapunov(a.T, -q).tolist(),
        # Our A^T X A - X + Q = 0 is scipy's a X a^T - X + q = 0 with a = A^T.
        "Xd": sl.solve_discrete_lyapunov(ad.T, q).tolist(),
        # A non-symmetric Q (ours then solves the general Sylvester form).
        "Xcn": sl.solve_continuous_lyapunov(a.T, -np.array(case["Qn"])).tolist(),
        "Xdn": sl.solve_discrete_lyapunov(ad.T, np.array(case["Qn"])).tolist(),
        "eig": [[float(z.real), float(z.imag)] for z in ev],
    })
print(json.dumps(out))
"#;

fn test_matrix(n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| {
        ((i * 7 + j * 13 + 3) as f64 * 0.37).sin() * 2.0 - if i == j { n as f64 * 0.8 } else { 0.0 }
    })
}

/// Eigenvalues and the continuous and discrete Lyapunov solutions against scipy
/// (`numpy.linalg.eigvals`, `scipy.linalg.solve_continuous_lyapunov`,
/// `solve_discrete_lyapunov`), for sizes 4 to 120 with complex and real eigenvalues, with a
/// symmetric and a non-symmetric `Q`.
#[test]
fn eigenvalues_and_lyapunov_match_scipy() {
    let sizes = [4usize, 17, 60, 120];
    let mut cases = Vec::new();
    let mut ours = Vec::new();
    for &n in &sizes {
        let a = test_matrix(n);
        let q = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0 + (i % 3) as f64
            } else {
                0.2 / (1.0 + (i as f64 - j as f64).abs())
            }
        });
        // Scaled so that the discrete system is Schur stable.
        let scale = 2.0 * a.norm();
        let xc = solve_continuous_lyapunov(&a, &q).unwrap();
        let xd = solve_discrete_lyapunov(&(&a / scale), &q).unwrap();
        let eig = eigenvalues(&a).unwrap();
        let qn = DMatrix::from_fn(n, n, |i, j| ((3 * i + j) as f64 * 0.21).cos());
        let xcn = solve_continuous_lyapunov(&a, &qn).unwrap();
        let xdn = solve_discrete_lyapunov(&(&a / scale), &qn).unwrap();
        cases.push(
            serde_json::json!({"A": rows(&a), "Q": rows(&q), "Qn": rows(&qn), "scale": scale}),
        );
        ours.push((a, xc, xd, eig, xcn, xdn));
    }
    let Some(py) = python() else { return };
    let theirs = run_python(&py, SCIPY_LYAPUNOV, &Value::from(cases).to_string());
    for (k, (a, xc, xd, eig, xcn, xdn)) in ours.iter().enumerate() {
        let n = a.nrows();
        let rel = |x: &DMatrix<f64>, r: &DMatrix<f64>| (x - r).norm() / r.norm();
        let (rc, rd) = (matrix(&theirs[k]["Xc"]), matrix(&theirs[k]["Xd"]));
        // Both backward stable: agreement to the condition number times eps (small here).
        assert!(
            rel(xc, &rc) < 1e-10,
            "n = {n}: continuous {:e}",
            rel(xc, &rc)
        );
        assert!(rel(xd, &rd) < 1e-10, "n = {n}: discrete {:e}", rel(xd, &rd));
        let (rcn, rdn) = (matrix(&theirs[k]["Xcn"]), matrix(&theirs[k]["Xdn"]));
        assert!(
            rel(xcn, &rcn) < 1e-10,
            "n = {n}: continuous, Q not symmetric {:e}",
            rel(xcn, &rcn)
        );
        assert!(
            rel(xdn, &rdn) < 1e-10,
            "n = {n}: discrete, Q not symmetric {:e}",
            rel(xdn, &rdn)
        );
        let reference: Vec<Complex<f64>> = theirs[k]["eig"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| Complex::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect();
        assert_eq!(reference.len(), eig.len());
        // Each of ours has a reference eigenvalue within 1e-9 |A|, and vice versa.
        let tol = 1e-9 * a.norm();
        for (set, other) in [(eig, &reference), (&reference, eig)] {
            for z in set.iter() {
                let d = other
                    .iter()
                    .map(|w| (z - w).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(d < tol, "n = {n}: eigenvalue {z} has no match ({d:e})");
            }
        }
    }
}

const SCIPY_VAN_DER_POL: &str = r#"
import json, sys
import numpy as np
from scipy.integrate import solve_ivp
mu = json.load(sys.stdin)["mu"]
f = lambda t, x: [x[1], mu * (1 - x[0] ** 2) * x[1] - x[0]]
def top(t, x):
    return x[1]
top.direction = -1
# A long run from (2, 0) settles on the cycle; the period is the time between the last two
# maxima of x (where xdot crosses zero downwards).
sol = solve_ivp(f, (0, 300), [2.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-13, events=top)
te, ye = sol.t_events[0], sol.y_events[0]
period = te[-1] - te[-2]
# The nontrivial Floquet multiplier of a planar cycle is exp(integral of div f = mu (1 - x^2)).
g = lambda t, z: [z[1], mu * (1 - z[0] ** 2) * z[1] - z[0], mu * (1 - z[0] ** 2)]
s2 = solve_ivp(g, (0, period), [ye[-1][0], ye[-1][1], 0.0], method="DOP853", rtol=1e-13, atol=1e-13)
print(json.dumps({"period": period, "x_max": ye[-1][0], "multiplier": float(np.exp(s2.y[2, -1])),
                  "periods": [te[-1] - te[-2], te[-2] - te[-3]]}))
"#;

/// The Van der Pol (mu = 1) cycle: its period against a long scipy solve_ivp run and its
/// nontrivial Floquet multiplier against exp(integral of the divergence along the orbit).
#[test]
fn van_der_pol_cycle_matches_scipy() {
    use drake_core::analysis::limit_cycle::{find_limit_cycle, LimitCycleOptions};
    use drake_examples::VanDerPol;
    let sys = VanDerPol::new(1.0).system();
    let reference = python().map(|py| run_python(&py, SCIPY_VAN_DER_POL, r#"{"mu": 1.0}"#));
    for segments in [1, 4] {
        let opts = LimitCycleOptions {
            segments,
            ..Default::default()
        };
        let lc = find_limit_cycle(&sys, &[2.0, 0.0], &[], &opts).unwrap();
        assert!(lc.stable);
        assert!((lc.floquet_multipliers[lc.trivial_multiplier] - 1.0).norm() < 1e-7);
        let Some(r) = &reference else { return };
        let period = r["period"].as_f64().unwrap();
        // The scipy run has converged: its last two periods agree.
        let ps = r["periods"].as_array().unwrap();
        assert!((ps[0].as_f64().unwrap() - ps[1].as_f64().unwrap()).abs() < 1e-10);
        assert!(
            (lc.period - period).abs() < 1e-8,
            "period {} vs scipy {period}",
            lc.period
        );
        let mult = r["multiplier"].as_f64().unwrap();
        let ours = lc.floquet_multipliers[1 - lc.trivial_multiplier];
        assert!(ours.im.abs() < 1e-12);
        assert!(
            (ours.re - mult).abs() < 1e-6 * mult,
            "multiplier {} vs exp(int div) {mult}",
            ours.re
        );
    }
}

/// The rimless wheel's rolling gait through the Poincare map across the collision guard:
/// the closed-form post-collision speed, step time and multiplier cos(2 alpha)^2, and a
/// simulation from the cycle's state repeats it step after step.
#[test]
fn rimless_wheel_cycle_is_confirmed_by_simulation() {
    use drake_core::analysis::limit_cycle::{
        cycle_region, find_limit_cycle, LimitCycleOptions, Section,
    };
    use drake_core::{simulate, SimulationOptions};
    use drake_examples::RimlessWheel;
    let wheel = RimlessWheel::default();
    let w = wheel.rolling_speed();
    let opts = LimitCycleOptions {
        section: Section::Event(0),
        ..Default::default()
    };
    let guess = wheel.post_collision_state(1.3 * w);
    let lc = find_limit_cycle(wheel.hybrid(), &guess, &[], &opts).unwrap();
    assert!((lc.x0[2] - w).abs() < 1e-8, "speed {} vs {w}", lc.x0[2]);
    assert!((lc.x0[1] - (wheel.gamma - wheel.alpha)).abs() < 1e-12);
    assert!(
        (lc.period - wheel.rolling_period()).abs() < 1e-8,
        "{} vs {}",
        lc.period,
        wheel.rolling_period()
    );
    let nontrivial = lc.floquet_multipliers[1 - lc.trivial_multiplier];
    assert!(lc.floquet_multipliers[lc.trivial_multiplier].norm() < 1e-5);
    assert!(
        (nontrivial.re - wheel.rolling_multiplier()).abs() < 1e-5,
        "{nontrivial}"
    );
    assert!(lc.stable);
    // Its sampled region along the speed direction: every post-collision speed that carries
    // the wheel over the top of the stance, w > sqrt(2 (g/l) (1 - cos(gamma - alpha))),
    // rolls into the cycle; slower ones rock back.
    let region = cycle_region(wheel.hybrid(), &lc, &[], &opts, 1.0).unwrap();
    assert_eq!(region.directions.len(), 1);
    let d = &region.directions[0];
    assert!(
        d[0].abs() < 1e-9 && (d[1].abs() - 1.0).abs() < 1e-9,
        "{d:?}"
    );
    let w_min = (2.0 * wheel.g_over_l * (1.0 - (wheel.gamma - wheel.alpha).cos())).sqrt();
    let [lo, hi] = region.intervals[0];
    let lowest = w + (lo * d[1]).min(hi * d[1]);
    assert!(
        (lowest - w_min).abs() < 1e-4,
        "lowest speed {lowest} vs {w_min}: {region:?}"
    );
    assert!(lo.abs().min(hi.abs()) < 1.0 && lo.abs().max(hi.abs()) == 1.0);
    // Five steps from the cycle's state: collisions every period, each back at x0.
    let sim = simulate(
        wheel.hybrid(),
        (0.0, 5.5 * lc.period),
        Some(&lc.x0),
        &SimulationOptions::with_tolerance(1e-12),
    )
    .unwrap();
    let breaks = sim.state.break_times();
    assert_eq!(breaks.len(), 5, "{breaks:?}");
    for (k, &tb) in breaks.iter().enumerate() {
        assert!(
            (tb - (k + 1) as f64 * lc.period).abs() < 1e-8,
            "step {k} at {tb}"
        );
        let after = sim.state.eval_after(tb);
        for (a, b) in after.iter().zip(&lc.x0) {
            assert!((a - b).abs() < 1e-8, "step {k}: {after:?} vs {:?}", lc.x0);
        }
    }
}

/// The cubic `xdot = -x + x^3` (the manual's SimpleCT, not a polynomial system: through its
/// Taylor approximation) has the region of attraction `|x| < 1`; the verified one is it to
/// 1e-3 and no larger.
#[test]
fn cubic_region_of_attraction_is_the_unit_interval() {
    use drake_core::analysis::roa::{region_of_attraction, RoaOptions};
    let roa = region_of_attraction(
        &drake_examples::SimpleCt,
        &[0.0],
        &[],
        &RoaOptions::default(),
    )
    .unwrap();
    assert!(roa.from_taylor);
    let p = roa.p.as_ref().unwrap()[(0, 0)];
    let radius = (roa.level / p).sqrt();
    assert!(
        radius <= 1.0 + 1e-9 && radius > 1.0 - 1e-3,
        "radius {radius}"
    );
    assert!(roa.contains(&[0.999]) && !roa.contains(&[1.0]));
}

/// The Van der Pol oscillator in reverse time: the verified region's states converge to the
/// origin in simulation, and the level is close to (and not above) the largest level of `V`
/// on which `Vdot < 0`, found by sampling rays.
#[test]
fn van_der_pol_region_of_attraction_is_confirmed_by_simulation() {
    use drake_core::analysis::roa::{region_of_attraction, RoaOptions};
    use drake_core::{simulate, Recording, SimulationOptions};
    use drake_examples::VanDerPol;
    let sys = VanDerPol::reversed(1.0).system();
    let roa = region_of_attraction(&sys, &[0.0, 0.0], &[], &RoaOptions::default()).unwrap();
    assert!(roa.from_taylor && !roa.global);
    let p = roa.p.clone().unwrap();
    let v = |x: &[f64]| roa.value(x);
    let vdot = |x: &[f64]| {
        let mut f = [0.0; 2];
        drake_core::System::dynamics(&sys, 0.0, x, &[], &mut f).unwrap();
        2.0 * (p[(0, 0)] * x[0] * f[0]
            + p[(0, 1)] * (x[0] * f[1] + x[1] * f[0])
            + p[(1, 1)] * x[1] * f[1])
    };
    // rho* = min V over the first point of each ray where Vdot >= 0.
    let mut rho_star = f64::INFINITY;
    for k in 0..2000 {
        let th = std::f64::consts::TAU * k as f64 / 2000.0;
        let d = [th.cos(), th.sin()];
        let mut r = 1e-3;
        while vdot(&[r * d[0], r * d[1]]) < 0.0 && r < 10.0 {
            r += 1e-3;
        }
        rho_star = rho_star.min(v(&[r * d[0], r * d[1]]));
    }
    assert!(
        roa.level <= rho_star * (1.0 + 1e-3),
        "{} > {rho_star}",
        roa.level
    );
    assert!(roa.level >= 0.9 * rho_star, "{} << {rho_star}", roa.level);
    // Sampled initial states inside the region converge.
    let opts = SimulationOptions {
        recording: Recording::Off,
        ..SimulationOptions::with_tolerance(1e-8)
    };
    let mut inside = 0;
    for i in -12..=12 {
        for j in -12..=12 {
            let x = [i as f64 * 0.2, j as f64 * 0.2];
            if !roa.contains(&x) {
                continue;
            }
            inside += 1;
            let sim = simulate(&sys, (0.0, 25.0), Some(&x), &opts).unwrap();
            let end = sim.final_state[0].hypot(sim.final_state[1]);
            assert!(end < 1e-3, "from {x:?}: |x(25)| = {end}");
        }
    }
    assert!(inside > 50, "only {inside} samples inside");
}

/// A funnel around a Van der Pol (mu = 1) trajectory: states started on (just inside) the
/// funnel's boundary at t0 stay inside it at every sample time, and the plot is written.
#[test]
fn van_der_pol_funnel_holds_in_simulation() {
    use drake_core::analysis::funnel::{funnel, FunnelOptions};
    use drake_core::{simulate, SimulationOptions};
    use drake_examples::VanDerPol;
    let sys = VanDerPol::new(1.0).system();
    let opts = SimulationOptions::with_tolerance(1e-10);
    let nominal = simulate(&sys, (0.0, 2.0), Some(&[2.0, 0.0]), &opts)
        .unwrap()
        .state;
    let fopts = FunnelOptions {
        final_level: 0.05,
        intervals: 20,
        ..Default::default()
    };
    let f = funnel(&sys, &nominal, None, &fopts).unwrap();
    assert!(f.levels.iter().all(|&r| r > 0.0));
    let s0 = f.s[0].clone();
    let eig = s0.clone().symmetric_eigen();
    let inv_sqrt = &eig.eigenvectors
        * DMatrix::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()))
        * eig.eigenvectors.transpose();
    for j in 0..16 {
        let th = std::f64::consts::TAU * j as f64 / 16.0;
        let e = nalgebra::DVector::from_column_slice(&[th.cos(), th.sin()]);
        let d = &inv_sqrt * e * (0.999 * f.levels[0]).sqrt();
        let x0 = [f.nominal[0][0] + d[0], f.nominal[0][1] + d[1]];
        assert!((f.value(0, &x0) - 0.999 * f.levels[0]).abs() < 1e-9);
        let sim = simulate(&sys, (0.0, 2.0), Some(&x0), &opts).unwrap();
        for (k, &t) in f.times.iter().enumerate() {
            let v = f.value(k, &sim.state.eval(t));
            assert!(
                v <= f.levels[k] * (1.0 + 1e-6),
                "direction {j}, t = {t}: V = {v} > {}",
                f.levels[k]
            );
        }
    }
    let path = std::env::temp_dir().join("drake_vdp_funnel.png");
    f.plot(&path, 0).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() > 1000);
}

/// Points of the Van der Pol (mu = 1) cycle, sampled over one period from a state on it.
fn van_der_pol_cycle() -> (drake_core::analysis::limit_cycle::LimitCycle, Vec<[f64; 2]>) {
    use drake_core::analysis::limit_cycle::{find_limit_cycle, LimitCycleOptions};
    use drake_core::{simulate, SimulationOptions};
    let sys = drake_examples::VanDerPol::new(1.0).system();
    let lc = find_limit_cycle(&sys, &[2.0, 0.0], &[], &LimitCycleOptions::default()).unwrap();
    let opts = SimulationOptions::with_tolerance(1e-12);
    let tr = simulate(&sys, (0.0, lc.period), Some(&lc.x0), &opts)
        .unwrap()
        .state;
    let points = (0..4000)
        .map(|k| {
            let x = tr.eval(lc.period * k as f64 / 4000.0);
            [x[0], x[1]]
        })
        .collect();
    (lc, points)
}

/// The Lyapunov function search (degree 6, alternating with the multipliers) on the
/// reversed Van der Pol oscillator: its verified region is larger than the linearization's
/// quadratic one (the inscribed ball), holds no point of the unstable cycle that bounds the
/// true region of attraction (the forward oscillator's cycle), and its sampled states
/// converge to the origin in simulation.
#[test]
fn van_der_pol_searched_region_is_larger_and_confirmed_by_simulation() {
    use drake_core::analysis::roa::{region_of_attraction, RoaOptions, RoaSearch};
    use drake_core::{simulate, Recording, SimulationOptions};
    use drake_examples::VanDerPol;
    let sys = VanDerPol::reversed(1.0).system();
    let plain = region_of_attraction(&sys, &[0.0, 0.0], &[], &RoaOptions::default()).unwrap();
    let p = plain.p.clone().unwrap();
    let radius0 = (plain.level / p.symmetric_eigenvalues().max()).sqrt();
    let opts = RoaOptions {
        search: Some(RoaSearch::degree(6)),
        ..Default::default()
    };
    let roa = region_of_attraction(&sys, &[0.0, 0.0], &[], &opts).unwrap();
    let radius = roa.inscribed_radius.unwrap();
    eprintln!(
        "quadratic ball {radius0}, searched (degree 6) ball {radius}, {} alternations, {} SDPs",
        roa.search_iterations, roa.sdp_solves
    );
    assert!(roa.from_taylor && roa.v.degree() == 6);
    assert!(radius > 1.1 * radius0, "{radius} vs {radius0}");
    // The cycle bounds the true region: the verified one stays inside it.
    let (_, cycle) = van_der_pol_cycle();
    let nearest = cycle
        .iter()
        .map(|x| x[0].hypot(x[1]))
        .fold(f64::INFINITY, f64::min);
    assert!(radius < nearest, "{radius} vs cycle at {nearest}");
    for x in &cycle {
        assert!(!roa.contains(x), "the cycle's {x:?} is inside");
    }
    let sim_opts = SimulationOptions {
        recording: Recording::Off,
        ..SimulationOptions::with_tolerance(1e-8)
    };
    let mut inside = 0;
    for i in -15..=15 {
        for j in -15..=15 {
            let x = [i as f64 * 0.2, j as f64 * 0.2];
            if !roa.contains(&x) {
                continue;
            }
            inside += 1;
            let sim = simulate(&sys, (0.0, 30.0), Some(&x), &sim_opts).unwrap();
            let end = sim.final_state[0].hypot(sim.final_state[1]);
            assert!(end < 1e-3, "from {x:?}: |x(30)| = {end}");
        }
    }
    assert!(inside > 60, "only {inside} samples inside");
}

/// The region of attraction of the (forward) Van der Pol cycle from its transverse
/// dynamics, sampled on the Poincare section through the cycle's state normal to the flow
/// (the x axis): every state of that line returns to the cycle except the unstable origin,
/// which the sampling does not hit, so the estimate is the whole segment asked for; states
/// sampled along it (some close to the origin) converge to the cycle in simulation. (A
/// cycle whose region is bounded on the section by an unstable cycle is a unit test of
/// `cycle_region` in core.)
#[test]
fn van_der_pol_cycle_region_is_confirmed_by_simulation() {
    use drake_core::analysis::limit_cycle::{cycle_region, LimitCycleOptions};
    use drake_core::{simulate, Recording, SimulationOptions};
    let sys = drake_examples::VanDerPol::new(1.0).system();
    let (lc, cycle) = van_der_pol_cycle();
    let region = cycle_region(&sys, &lc, &[], &LimitCycleOptions::default(), 3.0).unwrap();
    assert_eq!(region.directions.len(), 1);
    let d = &region.directions[0];
    // The section through (x*, 0) normal to the flow (0, -x*) is the x axis.
    assert!(
        lc.x0[1].abs() < 1e-9 && d[1].abs() < 1e-9,
        "{d:?} {:?}",
        lc.x0
    );
    assert_eq!(region.intervals[0], [-3.0, 3.0]);
    let distance = |x: &[f64]| {
        cycle
            .iter()
            .map(|c| (c[0] - x[0]).hypot(c[1] - x[1]))
            .fold(f64::INFINITY, f64::min)
    };
    let opts = SimulationOptions {
        recording: Recording::Off,
        ..SimulationOptions::with_tolerance(1e-10)
    };
    // Steps of 0.3 along the line, and starts 1e-3 on either side of the origin.
    let mut starts: Vec<f64> = (0..=20).map(|k| -3.0 + 0.3 * k as f64).collect();
    starts.extend([-lc.x0[0] / d[0] - 1e-3, -lc.x0[0] / d[0] + 1e-3]);
    for s in starts {
        let x0 = [lc.x0[0] + s * d[0], lc.x0[1] + s * d[1]];
        let sim = simulate(&sys, (0.0, 60.0), Some(&x0), &opts).unwrap();
        let e = distance(&sim.final_state);
        assert!(e < 1e-2, "from {x0:?}: {e} from the cycle");
    }
}
