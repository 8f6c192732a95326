//! The manual's control examples end to end, each as a plant FMU and a controller FMU
//! composed as an SSP (`drake compose feedback`), simulated in our master and in fmpy's
//! `simulate_ssp`, and animated from the master's result (`drake animate --trajectory`):
//!
//! - the acrobot (`examples/urdf/Acrobot.urdf`) balanced upright by LQR with its elbow torque
//!   limited to 20 N m (`drake lqr --input-limits --export`);
//! - the acrobot swung up by energy shaping with a hybrid switch to LQR near upright (the
//!   runtime's `AcrobotSwingUp` example: `drake export AcrobotSwingUp`);
//! - the cart-pole (`examples/urdf/CartPole.urdf`) swung up by direct collocation with input
//!   limits and a bounded track (`drake trajopt --state-bounds`), stabilized by the plan's TVLQR
//!   (`--export`).
//!
//! (The pendulum's LQR with limits runs the same way in `design_cli.rs`.)
//!
//! References: the same loops built natively in this process from core's systems (the
//! examples crate's `control` and `swing_up` modules). The master holds each FMU's input over
//! a communication step of `h` (zero-order hold), while the native loop feeds back
//! continuously; that difference is first order in `h`, so the tests check it at `h` = 1 ms
//! and 0.5 ms: it must shrink by half (within 0.35 to 0.65) and be small at 1 ms. fmpy runs
//! the same SSP at 1 ms; its coupling order differs from ours, so it is held to the same
//! first-order bound (three times our 1 ms difference) and to the same final states.

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use drake_core::combinations::feedback;
use drake_core::multibody::RigidBodyPlant;
use drake_core::planning::direct_collocation;
use drake_core::visualization::{decode_gif, decode_gif_info};
use drake_core::{simulate, SimulationOptions, System, Trajectory};
use drake_examples::control::cart_pole_problem;
use drake_examples::swing_up::{acrobot_plant, acrobot_swing_up, acrobot_upright_lqr, wrap_to};
use serde_json::Value;
use support::{
    drake, drake_json, export, path_str, python, run_python, scratch, validated_by_fmpy, workspace,
    Table,
};

fn urdf(name: &str) -> String {
    path_str(&workspace().join(format!("examples/urdf/{name}.urdf"))).to_string()
}

/// `drake compose feedback plant controller --start ...` into `dir/name.ssp`.
fn compose(dir: &Path, name: &str, plant: &Path, controller: &Path, starts: &[String]) -> PathBuf {
    let ssp = dir.join(format!("{name}.ssp"));
    let mut args = vec!["compose", "feedback", path_str(plant), path_str(controller)];
    for s in starts {
        args.extend(["--start", s]);
    }
    args.extend(["-o", path_str(&ssp)]);
    let (ok, out, err) = drake(&args);
    assert!(ok, "compose:\n{out}\n{err}");
    ssp
}

/// `drake simulate ssp` for `stop` s at communication step `h`: the result's CSV and table.
fn master(ssp: &Path, stop: f64, h: f64) -> (PathBuf, Table) {
    let csv = ssp.with_extension(format!("{h}.csv"));
    let (ok, out, err) = drake(&[
        "simulate",
        path_str(ssp),
        "--stop-time",
        &stop.to_string(),
        "--step-size",
        &h.to_string(),
        "-o",
        path_str(&csv),
    ]);
    assert!(ok, "simulate:\n{out}\n{err}");
    let t = Table::read(&csv);
    (csv, t)
}

/// fmpy's `simulate_ssp` of `ssp` (1 ms steps, the start values `starts`): the columns
/// `cols` at each of `times` (the first row at or after it), one list per time.
fn fmpy_ssp(
    py: &Path,
    ssp: &Path,
    stop: f64,
    starts: &[(&str, f64)],
    cols: &[&str],
    times: &[f64],
) -> Vec<Vec<f64>> {
    let code = r#"
import sys, json, types, numpy as np
from fmpy.ssp.simulation import simulate_ssp
P = types.SimpleNamespace
a = json.loads(sys.argv[2])
ps = P(parameters=[P(name=n, value=v) for n, v in a['starts']])
r = simulate_ssp(sys.argv[1], stop_time=a['stop'], step_size=0.001, parameter_set=ps)
out = []
for t in a['times']:
    k = min(int(np.searchsorted(r['time'], t - 1e-9)), len(r) - 1)
    out.append([float(r['time'][k])] + [float(r[c][k]) for c in a['cols']])
print(json.dumps(out))
"#;
    let arg = serde_json::json!({"starts": starts, "stop": stop, "cols": cols, "times": times});
    let out = run_python(py, code, &[path_str(ssp), &arg.to_string()]);
    serde_json::from_str(out.trim()).unwrap()
}

/// The row of `t` in a result table (the first at or after `t`).
fn row_at(t: &Table, time: f64) -> &[f64] {
    let k = t.rows.iter().position(|r| r[0] >= time - 1e-9).unwrap();
    &t.rows[k]
}

/// The largest difference over `times` between `columns` of `table` and the native
/// trajectory's elements `offset..` (angles compared as they are: both start alike).
fn worst(
    table: &Table,
    columns: &[String],
    native: &Trajectory,
    offset: usize,
    times: &[f64],
) -> f64 {
    let idx: Vec<usize> = columns
        .iter()
        .map(|c| table.header.iter().position(|h| h == c).unwrap())
        .collect();
    let mut w = 0.0f64;
    for &t in times {
        let r = row_at(table, t);
        let x = native.eval(r[0]);
        for (k, &j) in idx.iter().enumerate() {
            w = w.max((r[j] - x[offset + k]).abs());
        }
    }
    w
}

fn early_times() -> Vec<f64> {
    (1..=20).map(|i| i as f64 * 0.05).collect()
}

/// The first-order check of the module docs: the master at 1 ms and 0.5 ms against the
/// native loop over `times`; returns the 1 ms difference.
fn first_order(
    ssp: &Path,
    stop: f64,
    columns: &[String],
    native: &Trajectory,
    offset: usize,
    times: &[f64],
) -> f64 {
    let (_, t1) = master(ssp, stop, 0.001);
    let (_, t2) = master(ssp, stop, 0.0005);
    let (e1, e2) = (
        worst(&t1, columns, native, offset, times),
        worst(&t2, columns, native, offset, times),
    );
    assert!(e1 < 1e-2, "1 ms steps: {e1} from the native loop");
    assert!(
        (0.35..=0.65).contains(&(e2 / e1)),
        "halving the step: {e1} -> {e2} (ratio {})",
        e2 / e1
    );
    e1
}

/// `drake animate NAME --trajectory csv` at 5 frames per second: the GIF has one frame per
/// 0.2 s of the run, and the plant moved (first and last frames differ).
fn animated(name: &str, csv: &Path, duration: f64) {
    let gif = csv.with_extension("gif");
    let (ok, out, err) = drake(&[
        "animate",
        name,
        "--trajectory",
        path_str(csv),
        "--fps",
        "5",
        "--size",
        "160x120",
        "-o",
        path_str(&gif),
    ]);
    assert!(ok, "animate:\n{out}\n{err}");
    let info = decode_gif_info(&gif).unwrap();
    let frames = (duration * 5.0 + 1e-9).floor() as usize + 1;
    assert_eq!((info.width, info.height, info.frames), (160, 120, frames));
    let images = decode_gif(&gif).unwrap();
    let (a, b) = (&images[0], &images[images.len() - 1]);
    let moved = (0..160)
        .flat_map(|x| (0..120).map(move |y| (x, y)))
        .any(|(x, y)| a.pixel(x, y) != b.pixel(x, y));
    assert!(
        moved,
        "the first and last frames of {} are the same",
        gif.display()
    );
}

/// The native closed loop of the acrobot under its upright LQR (`Q = diag(10, 10, 1, 1)`,
/// `R = 1`) clamped to 20 N m, from `x0`: the state `[saturation mode, x]` over `[0, stop]`.
fn native_acrobot_lqr(x0: &[f64], stop: f64) -> Trajectory {
    let plant = acrobot_plant().unwrap();
    let up = acrobot_upright_lqr(&plant).unwrap();
    let c = up
        .controller_for(&plant)
        .unwrap()
        .with_input_limits(vec![-20.0], vec![20.0])
        .unwrap();
    let sys = feedback(plant, c).unwrap();
    let mut x = vec![0.0; sys.num_states()];
    sys.initial_state(0.0, &[], &mut x);
    x[1..].copy_from_slice(x0);
    simulate(
        &sys,
        (0.0, stop),
        Some(&x),
        &SimulationOptions::with_tolerance(1e-10),
    )
    .unwrap()
    .state
}

const ACROBOT_STATES: [&str; 4] = ["shoulder", "elbow", "shoulder_dot", "elbow_dot"];

fn columns(component: &str, names: &[&str]) -> Vec<String> {
    names.iter().map(|n| format!("{component}.{n}")).collect()
}

fn starts(component: &str, names: &[&str], x0: &[f64]) -> Vec<String> {
    names
        .iter()
        .zip(x0)
        .map(|(n, v)| format!("{component}.state.{n}={v}"))
        .collect()
}

/// The acrobot balanced by LQR with `|u| <= 20` N m: `drake lqr` on the URDF plant's FMU gives
/// the gains of core's design on the URDF (to 1e-6: the FMU's Jacobian), its controller FMU
/// passes fmpy's validation, and from near upright the loop in our master follows the native
/// loop to first order in the step and converges to upright; from further off the torque is
/// pinned at the limit and the master equals the native limited loop. fmpy's run follows the
/// native loop within the first-order bound and ends upright too; the master's run is
/// animated.
#[test]
fn acrobot_balanced_by_lqr_with_input_limits() {
    let d = scratch("control_acrobot_lqr");
    let plant = export(&d, &[&urdf("Acrobot")]);
    let c = d.join("AcrobotLqr.fmu");
    let r = drake_json(&[
        "lqr",
        path_str(&plant),
        "--at",
        &format!("state.shoulder={PI}"),
        "--q",
        "10,10,1,1",
        "--r",
        "1",
        "--input-limits",
        "-20,20",
        "--export",
        path_str(&c),
    ]);
    assert_eq!(r["input_limits"]["max"][0].as_f64(), Some(20.0), "{r}");
    let k: Vec<f64> = r["K"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let ours = acrobot_upright_lqr(&acrobot_plant().unwrap()).unwrap().k;
    for j in 0..4 {
        assert!(
            (k[j] - ours[(0, j)]).abs() <= 1e-6 * ours[(0, j)].abs(),
            "K[{j}]: FMU {} vs core {}",
            k[j],
            ours[(0, j)]
        );
    }
    let cols = columns("Acrobot", &ACROBOT_STATES);
    let times: Vec<f64> = (1..=20).map(|i| i as f64 * 0.25).collect();

    // From near upright: the native example's start.
    let x0 = [PI + 0.05, -0.05, 0.0, 0.0];
    let ssp = compose(
        &d,
        "near",
        &plant,
        &c,
        &starts("Acrobot", &ACROBOT_STATES, &x0),
    );
    let native = native_acrobot_lqr(&x0, 10.0);
    let e1 = first_order(&ssp, 10.0, &cols, &native, 1, &times);
    let (csv, t) = master(&ssp, 10.0, 0.001);
    let last = t.rows.last().unwrap();
    assert!(
        (last[1] - PI).abs() < 1e-6 && last[2].abs() < 1e-6,
        "{last:?}"
    );
    assert!(last[3].abs() < 1e-6 && last[4].abs() < 1e-6, "{last:?}");
    let torque = t.column("AcrobotLqr.elbow_torque");
    assert!(torque.iter().all(|u| u.abs() <= 20.0), "the limit holds");
    animated("Acrobot", &csv, 10.0);

    // From further off the limit is active from the start and the acrobot tumbles (this
    // LQR's region of attraction under the limit is small). While the torque is pinned at
    // the limit the held input is exact, so there the master equals the native limited loop
    // to the integrators' tolerances (1e-6 relative in the plant FMU, over one second of
    // a growing motion: 1e-5); an unlimited controller would have caught it instead.
    let x0 = [PI + 0.1, -0.05, 0.0, 0.5];
    let ssp_far = compose(
        &d,
        "far",
        &plant,
        &c,
        &starts("Acrobot", &ACROBOT_STATES, &x0),
    );
    let native = native_acrobot_lqr(&x0, 1.0);
    let (_, t) = master(&ssp_far, 1.0, 0.001);
    let torque = t.column("AcrobotLqr.elbow_torque");
    assert!(
        torque.iter().all(|u| *u == -20.0),
        "pinned at the limit: {torque:?}"
    );
    let e = worst(&t, &cols, &native, 1, &early_times());
    assert!(e < 1e-5, "at the limit: {e} from the native loop");

    let Some(py) = python() else { return };
    validated_by_fmpy(&py, &c);
    let st: Vec<(&str, f64)> = ["Acrobot.state.shoulder", "Acrobot.state.elbow"]
        .into_iter()
        .zip([PI + 0.05, -0.05])
        .collect();
    let f = fmpy_ssp(
        &py,
        &ssp,
        10.0,
        &st,
        &["Acrobot.shoulder", "Acrobot.elbow"],
        &[&times[..], &[10.0]].concat(),
    );
    let native = native_acrobot_lqr(&[PI + 0.05, -0.05, 0.0, 0.0], 10.0);
    for row in &f {
        let x = native.eval(row[0]);
        for k in 0..2 {
            assert!(
                (row[1 + k] - x[1 + k]).abs() <= 3.0 * e1,
                "fmpy at {}: {row:?} vs native {x:?} (ours {e1} off)",
                row[0]
            );
        }
    }
    let end = f.last().unwrap();
    assert!(
        (end[1] - PI).abs() < 1e-6 && end[2].abs() < 1e-6,
        "fmpy: {end:?}"
    );
}

/// The acrobot swung up from hanging (0.1 rad) by energy shaping, switching to LQR near
/// upright: the plant from URDF and the runtime's `AcrobotSwingUp` controller as FMUs (both
/// validated by fmpy), closed in our master and in fmpy's `simulate_ssp`. Both pump within
/// the 20 N m limit (active at times) and end upright at rest (angles wrapped, to 1e-6) at
/// 20 s, as the native example does. (The runs are not compared point by point: from the
/// elbow at rest the energy pumping amplifies the first tiny elbow rate, whose sign the
/// rounding of each run decides, so the native run and ours swing first to opposite sides;
/// each then reaches upright on its own path.) The master's run is animated.
#[test]
fn acrobot_swung_up_by_energy_shaping_then_lqr() {
    let d = scratch("control_acrobot_swing_up");
    let plant = export(&d, &[&urdf("Acrobot")]);
    let c = export(&d, &["AcrobotSwingUp"]);
    let x0 = [0.1, 0.0, 0.0, 0.0];
    let ssp = compose(
        &d,
        "swing",
        &plant,
        &c,
        &starts("Acrobot", &ACROBOT_STATES, &x0),
    );
    let cols = columns("Acrobot", &ACROBOT_STATES);
    // Native state: [saturation mode, controller mode, x].
    let native = acrobot_swing_up(&x0, 20.0).unwrap();
    let upright = |x: &[f64]| {
        let (d1, d2) = (wrap_to(x[0], PI) - PI, wrap_to(x[1], 0.0));
        d1.abs().max(d2.abs()).max(x[2].abs()).max(x[3].abs())
    };
    assert!(upright(&native.final_state[2..]) < 1e-6);
    let (csv, t) = master(&ssp, 20.0, 0.001);
    let last = t.rows.last().unwrap();
    assert!(upright(&last[1..5]) < 1e-6, "ours at 20 s: {last:?}");
    let torque = t.column("AcrobotSwingUp.elbow_torque");
    assert!(torque.iter().all(|u| u.abs() <= 20.0), "the limit holds");
    assert!(
        torque.iter().any(|u| u.abs() == 20.0),
        "the limit is active"
    );
    animated("Acrobot", &csv, 20.0);

    let Some(py) = python() else { return };
    validated_by_fmpy(&py, &plant);
    validated_by_fmpy(&py, &c);
    let f = fmpy_ssp(
        &py,
        &ssp,
        20.0,
        &[("Acrobot.state.shoulder", 0.1)],
        &cols.iter().map(String::as_str).collect::<Vec<_>>(),
        &[20.0],
    );
    assert!(upright(&f[0][1..]) < 1e-6, "fmpy at 20 s: {:?}", f[0]);
}

/// The cart-pole swung up by `drake trajopt` on its URDF FMU (4 s, 21 knots, `|f| <= 100` N,
/// the cart within 2 m, `R = 0.01`, zero final force): the same plan as core's collocation of
/// the native problem (cost to 1e-6 relative, knots to 1e-5: the FMU's Jacobians), meeting
/// its bounds; its TVLQR controller FMU (validated by fmpy) closed around the plant from a
/// perturbed start tracks the plan and holds upright after it, in our master and in fmpy.
/// The master's run is animated.
#[test]
fn cart_pole_swung_up_by_collocation_and_tvlqr() {
    let d = scratch("control_cart_pole");
    let plant = export(&d, &[&urdf("CartPole")]);
    let c = d.join("CartPoleTvlqr.fmu");
    let plan_csv = d.join("plan.csv");
    let r = drake_json(&[
        "trajopt",
        path_str(&plant),
        "--from",
        "state.x=0,state.theta=0",
        "--to",
        &format!("state.theta={PI}"),
        "--duration",
        "4",
        "--knots",
        "21",
        "--input-limits",
        "-100,100",
        "--state-bounds",
        "state.x=-2:2",
        "--final-input",
        "f=0",
        "--r",
        "0.01",
        "--q",
        "10,10,1,1",
        "--output",
        path_str(&plan_csv),
        "--export",
        path_str(&c),
    ]);
    assert_eq!(r["converged"], Value::Bool(true), "{r}");
    let (native_plant, prob): (RigidBodyPlant, _) = cart_pole_problem().unwrap();
    let native = direct_collocation(&native_plant, &prob).unwrap();
    let cost = r["cost"].as_f64().unwrap();
    assert!(
        (cost - native.cost).abs() <= 1e-6 * native.cost,
        "cost {cost} vs core's {}",
        native.cost
    );
    let plan = Table::read(&plan_csv);
    assert_eq!(plan.rows.len(), 21);
    for (row, x) in plan.rows.iter().zip(&native.states) {
        for k in 0..4 {
            assert!(
                (row[1 + k] - x[k]).abs() < 1e-5,
                "knot {row:?} vs core {x:?}"
            );
        }
        assert!(
            row[1].abs() <= 2.0 + 1e-8 && row[5].abs() <= 100.0 + 1e-8,
            "{row:?}"
        );
    }
    let names = ["x", "theta", "x_dot", "theta_dot"];
    let x0 = [0.02, 0.05, 0.0, 0.0];
    let ssp = compose(&d, "loop", &plant, &c, &starts("CartPole", &names, &x0));
    let (csv, t) = master(&ssp, 15.0, 0.001);
    let track = |x: &[f64]| {
        (x[0])
            .abs()
            .max((x[1] - PI).abs())
            .max(x[2].abs())
            .max(x[3].abs())
    };
    let at4 = row_at(&t, 4.0);
    assert!(track(&at4[1..5]) < 0.05, "ours at the plan's end: {at4:?}");
    let last = t.rows.last().unwrap();
    assert!(track(&last[1..5]) < 1e-6, "ours at 15 s: {last:?}");
    animated("CartPole", &csv, 15.0);

    let Some(py) = python() else { return };
    validated_by_fmpy(&py, &plant);
    validated_by_fmpy(&py, &c);
    let cols = columns("CartPole", &names);
    let f = fmpy_ssp(
        &py,
        &ssp,
        15.0,
        &[("CartPole.state.x", 0.02), ("CartPole.state.theta", 0.05)],
        &cols.iter().map(String::as_str).collect::<Vec<_>>(),
        &[4.0, 15.0],
    );
    assert!(
        track(&f[0][1..]) < 0.05,
        "fmpy at the plan's end: {:?}",
        f[0]
    );
    assert!(track(&f[1][1..]) < 1e-6, "fmpy at 15 s: {:?}", f[1]);
}
