//! Multibody speed against pydrake's MultibodyPlant on the same URDFs, in one run.
//!
//! `cargo bench -p drake-core --bench multibody` prints a table: mass matrix and forward
//! dynamics evaluations per second for the acrobot and the 7-link arm (`examples/urdf/`), and
//! a 10 s passive acrobot simulation. pydrake's side comes from
//! `benchmarks/python/pydrake_multibody_bench.py`, run by this benchmark with
//! `target/pyenv/bin/python` (or `$DRAKE_PYTHON`; `scripts/python-env.sh` makes the venv);
//! without it those columns are empty. The bench also checks that both sides compute the
//! same `H` and `vdot` at a test state and the same final simulation state.
//!
//! States: `q[k][i] = 1.5 sin(0.37 k + 1.1 i + 0.2)`, `v[k][i] = 2 cos(0.53 k + 0.9 i)`,
//! `k = 0..63`, cycled (the formula of the Python script). Rust evaluations use the tree with
//! a preallocated workspace (`MultibodyTree::mass_matrix`, `actuated_forward_dynamics` with
//! zero input: CRBA + RNEA bias + sparse LTL solve) and, for comparison, the articulated-body
//! algorithm (`forward_dynamics_aba`). pydrake's numbers include its Python call overhead
//! (`SetPositions` + `CalcMassMatrix`, `SetPositionsAndVelocities` + `CalcTimeDerivatives`),
//! which is what a pydrake user pays per evaluation.
//!
//! Simulation: ours Dormand-Prince 5(4) at `rtol = atol = 1e-8`, no recording; pydrake
//! runge_kutta5 at target accuracy 1e-8 (max step 0.1), both from `x0 = [1, 0.5, 0, 0]`.

#![forbid(unsafe_code)]

use drake_core::multibody::RigidBodyPlant;
use drake_core::{simulate, Recording, SimulationOptions};
use nalgebra::DMatrix;
use std::hint::black_box;
use std::time::Instant;

const NSTATES: usize = 64;

fn root() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/..").to_string()
}

fn states(n: usize) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let q = (0..NSTATES)
        .map(|k| {
            (0..n)
                .map(|i| 1.5 * (0.37 * k as f64 + 1.1 * i as f64 + 0.2).sin())
                .collect()
        })
        .collect();
    let v = (0..NSTATES)
        .map(|k| {
            (0..n)
                .map(|i| 2.0 * (0.53 * k as f64 + 0.9 * i as f64).cos())
                .collect()
        })
        .collect();
    (q, v)
}

/// Median evaluations per second of `f(k)` over loops of `NSTATES` calls (>= 7 loops, >= 0.3 s).
fn rate(mut f: impl FnMut(usize)) -> f64 {
    for k in 0..NSTATES {
        f(k);
    }
    let mut rates = Vec::new();
    let start = Instant::now();
    while rates.len() < 7 || start.elapsed().as_secs_f64() < 0.3 {
        let t = Instant::now();
        for _ in 0..16 {
            for k in 0..NSTATES {
                f(k);
            }
        }
        rates.push((16 * NSTATES) as f64 / t.elapsed().as_secs_f64());
    }
    rates.sort_by(|a, b| a.total_cmp(b));
    rates[rates.len() / 2]
}

/// Median wall time of `f` (>= 7 runs, >= 0.3 s).
fn median_time(mut f: impl FnMut()) -> f64 {
    f();
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 7 || start.elapsed().as_secs_f64() < 0.3 {
        let t = Instant::now();
        f();
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(|a, b| a.total_cmp(b));
    times[times.len() / 2]
}

struct Model {
    name: &'static str,
    path: String,
    mass: f64,
    fd: f64,
    aba: f64,
    h0: DMatrix<f64>,
    vdot0: Vec<f64>,
}

fn bench_model(name: &'static str) -> Model {
    let path = format!("{}/examples/urdf/{name}.urdf", root());
    let plant = RigidBodyPlant::from_urdf_file(&path).expect("example URDF");
    let tree = plant.tree();
    let n = tree.num_dofs();
    let (q, v) = states(n);
    let u = vec![0.0; tree.num_actuators()];
    let zero = vec![0.0; n];
    let mut ws = tree.workspace();
    let mut h = DMatrix::zeros(n, n);
    let mut vdot = vec![0.0; n];
    let mass = rate(|k| {
        tree.mass_matrix(black_box(&q[k]), &mut ws, &mut h).unwrap();
        black_box(&h);
    });
    let fd = rate(|k| {
        tree.actuated_forward_dynamics(black_box(&q[k]), &v[k], &u, &mut ws, &mut vdot)
            .unwrap();
        black_box(&vdot);
    });
    // ABA takes generalized forces: damping is part of tau in the plant's dynamics; here the
    // undamped passive tau = 0 (the algorithm's cost, not a cross-check).
    let aba = rate(|k| {
        tree.forward_dynamics_aba(black_box(&q[k]), &v[k], &zero, &mut ws, &mut vdot)
            .unwrap();
        black_box(&vdot);
    });
    tree.mass_matrix(&q[0], &mut ws, &mut h).unwrap();
    let h0 = h.clone();
    tree.actuated_forward_dynamics(&q[0], &v[0], &u, &mut ws, &mut vdot)
        .unwrap();
    Model {
        name,
        path,
        mass,
        fd,
        aba,
        h0,
        vdot0: vdot.clone(),
    }
}

fn pydrake(models: &[Model], sim_urdf: &str) -> Option<serde_json::Value> {
    let root = root();
    let python =
        std::env::var("DRAKE_PYTHON").unwrap_or_else(|_| format!("{root}/target/pyenv/bin/python"));
    if !std::path::Path::new(&python).exists() {
        eprintln!("(no {python}: run scripts/python-env.sh for the pydrake columns)");
        return None;
    }
    let json = std::env::temp_dir().join("drake_pydrake_multibody.json");
    let mut cmd = std::process::Command::new(&python);
    cmd.arg(format!(
        "{root}/benchmarks/python/pydrake_multibody_bench.py"
    ));
    for m in models {
        cmd.args(["--urdf", &m.path]);
    }
    cmd.args([
        "--sim",
        sim_urdf,
        "--x0",
        "1.0,0.5,0,0",
        "--accuracy",
        "1e-8",
    ])
    .arg("--json")
    .arg(&json);
    match cmd.status() {
        Ok(s) if s.success() => serde_json::from_str(&std::fs::read_to_string(&json).ok()?).ok(),
        _ => {
            eprintln!("(pydrake multibody benchmark failed to run)");
            None
        }
    }
}

fn fmt_rate(r: f64) -> String {
    if r >= 1e6 {
        format!("{:.2} M/s", r / 1e6)
    } else {
        format!("{:.0} k/s", r / 1e3)
    }
}

fn max_diff(a: impl Iterator<Item = f64>, b: impl Iterator<Item = f64>) -> f64 {
    a.zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn main() {
    let models = vec![bench_model("Acrobot"), bench_model("Iiwa7")];
    let acrobot = RigidBodyPlant::from_urdf_file(&models[0].path).unwrap();
    let x0 = [1.0, 0.5, 0.0, 0.0];
    let opts = SimulationOptions {
        recording: Recording::Off,
        ..SimulationOptions::with_tolerance(1e-8)
    };
    let sim = simulate(&acrobot, (0.0, 10.0), Some(&x0), &opts).unwrap();
    let sim_time = median_time(|| {
        black_box(simulate(black_box(&acrobot), (0.0, 10.0), Some(&x0), &opts).unwrap());
    });
    let py = pydrake(&models, &models[0].path);
    let pym = |i: usize, key: &str| -> Option<f64> { py.as_ref()?["models"][i][key].as_f64() };

    println!(
        "\nMultibody: evaluations per second (median), ours vs pydrake {} MultibodyPlant",
        py.as_ref()
            .and_then(|p| p["drake_version"].as_str())
            .unwrap_or("(absent)")
    );
    println!(
        "{:<10} {:>5} {:<18} {:>11} {:>11} {:>8}   ours, ABA",
        "model", "dofs", "quantity", "ours", "pydrake", "ratio"
    );
    for (i, m) in models.iter().enumerate() {
        let n = m.h0.nrows();
        for (label, ours, key, extra) in [
            ("mass matrix", m.mass, "mass_matrix_per_s", String::new()),
            (
                "forward dynamics",
                m.fd,
                "forward_dynamics_per_s",
                fmt_rate(m.aba),
            ),
        ] {
            let theirs = pym(i, key);
            println!(
                "{:<10} {:>5} {:<18} {:>11} {:>11} {:>8}   {}",
                m.name,
                n,
                label,
                fmt_rate(ours),
                theirs.map(fmt_rate).unwrap_or_else(|| "-".into()),
                theirs
                    .map(|t| format!("{:.1}x", ours / t))
                    .unwrap_or_else(|| "-".into()),
                extra
            );
        }
        if let Some(p) = &py {
            let ph: Vec<f64> = p["models"][i]["mass_matrix_at_0"]
                .as_array()
                .map(|rows| {
                    rows.iter()
                        .flat_map(|r| r.as_array().cloned().unwrap_or_default())
                        .filter_map(|x| x.as_f64())
                        .collect()
                })
                .unwrap_or_default();
            let pv: Vec<f64> = p["models"][i]["vdot_at_0"]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default();
            let ours_h: Vec<f64> = (0..n)
                .flat_map(|r| (0..n).map(move |c| (r, c)))
                .map(|(r, c)| m.h0[(r, c)])
                .collect();
            println!(
                "{:<10}       check at state 0: max |H - H_drake| = {:.1e}, max |vdot - vdot_drake| = {:.1e}",
                "",
                max_diff(ours_h.into_iter(), ph.into_iter()),
                max_diff(m.vdot0.iter().copied(), pv.into_iter()),
            );
        }
    }
    let ps = py.as_ref().map(|p| &p["simulation"]);
    let psec = ps.and_then(|s| s["seconds"].as_f64());
    println!("\nPassive acrobot, 10 s from x0 = [1, 0.5, 0, 0] (median wall time)");
    println!("{:<44} {:>10} {:>7}", "", "seconds", "steps");
    println!(
        "{:<44} {:>10.6} {:>7}",
        "ours: Dormand-Prince 5(4), rtol = atol = 1e-8", sim_time, sim.stats.steps
    );
    if let (Some(s), Some(t)) = (ps, psec) {
        println!(
            "{:<44} {:>10.6} {:>7}",
            "pydrake: runge_kutta5, accuracy 1e-8",
            t,
            s["steps"].as_u64().unwrap_or(0)
        );
        let pf: Vec<f64> = s["final_state"]
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default();
        println!(
            "ratio {:.1}x; final states differ by {:.1e} (max abs)",
            t / sim_time,
            max_diff(sim.final_state.iter().copied(), pf.into_iter())
        );
    }
}
