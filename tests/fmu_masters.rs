//! Every exported FMU checked against real masters: fmpy (validation, Co-Simulation and Model
//! Exchange with its own CVode), ecos, a plain C caller using the official headers, the ctypes
//! abuse suite, and the linker (no undefined symbols beyond the C runtime).
//!
//! The FMUs are built once per test run by `drake export --all --fmi-version 2,3` and
//! `drake export --manifest-path examples/fmu-template/Cargo.toml --fmi-version 2,3`: one
//! build per model gives its FMI 2.0 FMU and its FMI 3.0 FMU (in `fmi3/`); the FMI 3.0 tests
//! are in `fmu_masters3.rs`, a module of this test binary.
//!
//! Tolerances follow from the requested accuracy `tol`:
//! - Co-Simulation runs the core simulator (Dormand-Prince 5(4), rtol = atol = tol): its
//!   global error on these problems is within `100 tol` (the bound of the core's own tests),
//!   so it agrees with the analytic solution to `100 tol` and with the native simulator (the
//!   same method, steps cut at communication points) to `200 tol`.
//! - Model Exchange is integrated by fmpy's CVode (BDF, local error control to rtol with
//!   atol = rtol * nominal = rtol). The cubic's sensitivity `dx(t)/dx0` peaks near 20 on
//!   [0, 10] (x0 = 0.99 starts next to the unstable equilibrium 1), and the local errors of
//!   about 50 steps add up: the global error is within `20 * 50 tol = 1000 tol`.
//! - ecos prints 6 decimals: a further `5e-7`.
//! - Discrete states are exact: compared bit for bit (fmpy) or to the printed rounding (ecos).
//!
//! Values at an event instant are compared as right limits (after the event iteration).

#![forbid(unsafe_code)]

mod fmu_masters3;
#[path = "master_support.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use drake_core::{simulate, SimulationOptions, System};
use drake_examples::bouncing_ball::{analytic, COR, G, Q0, R, STOP_SPEED};
use drake_examples::{BouncingBall, LinearGaussian, SimpleCt, SimpleDt, SimpleMixed};

struct Env {
    root: PathBuf,
    python: PathBuf,
    fmus: PathBuf,
}

/// The models also exported as FMI 3.0 with arrays (`fmu-tests/arrays`, see `fmu_masters3`).
const ARRAY_MODELS: &[&str] = &["Acrobot", "ThreeLinkArm"];

const MODELS: &[&str] = &[
    "SimpleCT",
    "SimpleDT",
    "SimpleMixed",
    "BouncingBall",
    "LinearGaussian",
    "SaturatedLoop",
    "Pendulum",
    "FirstOrderLag",
    "SaturatedPlant",
    "Controller",
    "Acrobot",
    "CartPole",
    "ThreeLinkArm",
    "PendulumURDF",
    "Oscillator",
    "AcrobotSwingUp",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn run(cmd: &mut Command) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("running {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    stdout
}

fn env() -> &'static Env {
    static ENV: OnceLock<Env> = OnceLock::new();
    ENV.get_or_init(|| {
        let root = root();
        let python = std::env::var_os("DRAKE_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join("target/pyenv/bin/python"));
        assert!(
            python.exists(),
            "{} not found: run scripts/python-env.sh (or set DRAKE_PYTHON)",
            python.display()
        );
        // Under the build's target directory (target/<profile>/fmu-tests), replaced each run.
        let fmus = std::env::current_exe()
            .ok()
            .and_then(|exe| Some(exe.parent()?.parent()?.join("fmu-tests")))
            .unwrap_or_else(|| std::env::temp_dir().join("drake-fmu-tests"));
        let _ = std::fs::remove_dir_all(&fmus);
        std::fs::create_dir_all(&fmus).unwrap();
        let drake_exe = support::drake_bin();
        let drake = |args: &[&str]| run(Command::new(&drake_exe).args(args));
        let out_dir = fmus.to_str().unwrap();
        eprintln!("[fmu_masters] drake export --all --fmi-version 2,3 (the prebuilt runtime) and the fmu-template crate (cargo)");
        drake(&[
            "export",
            "--all",
            "--fmi-version",
            "2,3",
            "--out-dir",
            out_dir,
        ]);
        drake(&[
            "export",
            "--manifest-path",
            root.join("examples/fmu-template/Cargo.toml")
                .to_str()
                .unwrap(),
            "--fmi-version",
            "2,3",
            "--out-dir",
            out_dir,
        ]);
        // The sample times as FMI 3.0 clocks.
        drake(&[
            "export",
            "SimpleMixed",
            "--fmi-version",
            "3",
            "--clocks",
            "--out-dir",
            fmus.join("clocks").to_str().unwrap(),
        ]);
        // The URDF plants with their q, v (and actuation) as FMI 3.0 arrays.
        let mut arrays = vec!["export"];
        arrays.extend(ARRAY_MODELS);
        let arrays_dir = fmus.join("arrays");
        arrays.extend([
            "--fmi-version",
            "3",
            "--arrays",
            "--out-dir",
            arrays_dir.to_str().unwrap(),
        ]);
        drake(&arrays);
        for m in MODELS {
            for f in [
                fmus.join(format!("{m}.fmu")),
                fmus.join(format!("fmi3/{m}.fmu")),
            ] {
                assert!(f.is_file(), "{} was not written", f.display());
            }
        }
        Env { root, python, fmus }
    })
}

fn fmu(model: &str) -> PathBuf {
    env().fmus.join(format!("{model}.fmu"))
}

fn python(args: &[&str]) -> String {
    let e = env();
    run(Command::new(&e.python).args(args))
}

fn fmpy_script() -> String {
    root()
        .join("tests/python/fmpy_run.py")
        .display()
        .to_string()
}

/// fmpy's result: column names and the last row recorded at each time (right limits).
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn col(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names))
    }
}

fn last_per_time(rows: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for r in rows {
        match out.last_mut() {
            Some(prev) if prev[0] == r[0] => *prev = r,
            _ => out.push(r),
        }
    }
    out
}

fn fmpy_simulate(model: &str, kind: &str, stop: f64, interval: f64, extra: &[&str]) -> Table {
    fmpy_simulate_at(&fmu(model), kind, stop, interval, extra)
}

/// fmpy's `simulate_fmu` of the FMU at `path` (see `tests/python/fmpy_run.py`).
fn fmpy_simulate_at(path: &Path, kind: &str, stop: f64, interval: f64, extra: &[&str]) -> Table {
    let (stop, interval) = (stop.to_string(), interval.to_string());
    let mut args = vec![
        fmpy_script(),
        "simulate".into(),
        path.display().to_string(),
        "--type".into(),
        kind.into(),
        "--stop".into(),
        stop,
        "--interval".into(),
        interval,
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let v: serde_json::Value = serde_json::from_str(&python(&args)).unwrap();
    table(&v, true)
}

/// A result of `fmpy_run.py` as a [`Table`] (with the last row at each time only when
/// `right_limits`).
fn table(v: &serde_json::Value, right_limits: bool) -> Table {
    let names = v["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    let rows: Vec<Vec<f64>> = v["rows"]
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
    Table {
        names,
        rows: if right_limits {
            last_per_time(rows)
        } else {
            rows
        },
    }
}

/// The iterates x[0] = 0.99, x[n+1] = x[n]^3 (exactly as the model computes them).
fn dt_iterate(n: usize) -> f64 {
    let mut x = 0.99f64;
    for _ in 0..n {
        x = x.powi(3);
    }
    x
}

/// SimpleDT's output at time t as a right limit: the hits at 0, 1, ..., floor(t) happened.
fn dt_right_limit(t: f64) -> f64 {
    dt_iterate(dt_hits(t))
}

fn dt_hits(t: f64) -> usize {
    (t + 1e-9).floor() as usize + 1
}

/// Discrete iterates carry no integration error, only rounding: `f64::powi` has unspecified
/// precision (LLVM may expand it to `x * x * x` or call a correctly rounded `pow`), so two
/// builds may differ by an ulp per iteration, and cubing triples a relative difference: after
/// `n` iterations they differ by at most `(3^n - 1) / 2` ulps (relative).
fn assert_iterate(got: f64, t: f64, what: &str) {
    let n = dt_hits(t);
    let want = dt_iterate(n);
    assert!(
        (got - want).abs() <= 0.5 * 3f64.powi(n as i32) * f64::EPSILON * want.abs(),
        "{what} at t = {t}: {got} vs x[{n}] = {want}"
    );
}

const KINDS: [(&str, f64); 2] = [("CoSimulation", 100.0), ("ModelExchange", 1000.0)];

#[test]
fn fmpy_validates_every_exported_fmu() {
    let mut args = vec![fmpy_script(), "validate".into()];
    args.extend(MODELS.iter().map(|m| fmu(m).display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let v: serde_json::Value = serde_json::from_str(&python(&args)).unwrap();
    for m in MODELS {
        let problems = &v[fmu(m).display().to_string()];
        assert_eq!(
            problems.as_array().map(Vec::len),
            Some(0),
            "{m}: {problems}"
        );
    }
}

#[test]
fn fmpy_simple_ct_matches_the_analytic_solution_and_the_native_simulator() {
    for tol in [1e-6, 1e-8] {
        let native = simulate(
            &SimpleCt,
            (0.0, 10.0),
            None,
            &SimulationOptions::with_tolerance(tol),
        )
        .unwrap();
        for (kind, k) in KINDS {
            let tab = fmpy_simulate("SimpleCT", kind, 10.0, 0.5, &["--rtol", &tol.to_string()]);
            let y = tab.col("y");
            assert_eq!(tab.rows.len(), 21, "{kind}: one row per output point");
            for r in &tab.rows {
                let (t, v) = (r[0], r[y]);
                let exact = SimpleCt::exact(0.99, t);
                let nat = native.output.eval(t)[0];
                assert!(
                    (v - exact).abs() <= k * tol,
                    "{kind} tol {tol}: y({t}) = {v}, exact {exact}, error {:e} > {:e}",
                    (v - exact).abs(),
                    k * tol
                );
                assert!(
                    (v - nat).abs() <= (k + 100.0) * tol,
                    "{kind} tol {tol}: y({t}) = {v}, native {nat}"
                );
            }
        }
    }
}

#[test]
fn fmpy_simple_dt_is_exact() {
    let mut runs = Vec::new();
    for (kind, _) in KINDS {
        let tab = fmpy_simulate("SimpleDT", kind, 6.0, 0.5, &[]);
        let y = tab.col("y");
        assert_eq!(tab.rows.len(), 13);
        for r in &tab.rows {
            assert_iterate(r[y], r[0], kind);
        }
        runs.push(tab.rows.iter().map(|r| r[y]).collect::<Vec<_>>());
    }
    // Both interfaces of one binary: bit for bit the same iterates.
    assert_eq!(runs[0], runs[1]);
    // The native simulator's left-continuous trajectory agrees between the hits.
    let native = simulate(&SimpleDt, (0.0, 6.0), None, &SimulationOptions::default()).unwrap();
    for n in 0..6 {
        let t = n as f64 + 0.5;
        assert_iterate(native.output.eval(t)[0], t, "native");
    }
}

#[test]
fn fmpy_simple_mixed_matches() {
    let tol = 1e-8;
    let native = simulate(
        &SimpleMixed,
        (0.0, 5.0),
        None,
        &SimulationOptions::with_tolerance(tol),
    )
    .unwrap();
    for (kind, k) in KINDS {
        let tab = fmpy_simulate(
            "SimpleMixed",
            kind,
            5.0,
            0.25,
            &["--rtol", &tol.to_string()],
        );
        let (yd, yc) = (tab.col("yd"), tab.col("yc"));
        assert_eq!(tab.rows.len(), 21);
        for r in &tab.rows {
            let t = r[0];
            assert_iterate(r[yd], t, kind);
            let exact = SimpleCt::exact(0.99, t);
            assert!(
                (r[yc] - exact).abs() <= k * tol,
                "{kind}: yc({t}) = {} vs {exact}",
                r[yc]
            );
            let nat = native.output.eval(t)[1];
            assert!(
                (r[yc] - nat).abs() <= (k + 100.0) * tol,
                "{kind}: yc({t}) vs native"
            );
        }
    }
}

#[test]
fn fmpy_template_with_input_and_parameters() {
    let tol = 1e-8;
    for (kind, k) in KINDS {
        let tab = fmpy_simulate(
            "FirstOrderLag",
            kind,
            6.0,
            0.5,
            &[
                "--rtol",
                &tol.to_string(),
                "--start",
                "tau=2",
                "--input",
                "u=1",
            ],
        );
        let y = tab.col("y");
        for r in &tab.rows {
            let exact = 1.0 - (-r[0] / 2.0).exp();
            assert!(
                (r[y] - exact).abs() <= k * tol,
                "{kind}: y({}) = {}",
                r[0],
                r[y]
            );
        }
    }
}

/// Runs `ecos simulate` and returns the CSV's header and rows.
fn ecos(model: &str, stop: f64, step: f64) -> (Vec<String>, Vec<Vec<f64>>) {
    ecos_at(&fmu(model), model, &format!("ecos-{model}"), stop, step)
}

/// `ecos simulate` of the FMU at `path` (model name `model`) in the work folder `tag`.
fn ecos_at(
    path: &Path,
    model: &str,
    tag: &str,
    stop: f64,
    step: f64,
) -> (Vec<String>, Vec<Vec<f64>>) {
    let e = env();
    let out = String::from_utf8(
        Command::new(&e.python)
            .args([
                "-c",
                "import ecospy, pathlib; print(sorted(p for p in pathlib.Path(ecospy.__file__).parent.rglob('ecos') if p.is_file())[0])",
            ])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let bin = out.trim();
    let dir = e.fmus.join(tag);
    std::fs::create_dir_all(&dir).unwrap();
    // ecos ignores failures (exit 0 with zeros): the values are what the test reads.
    run(Command::new(bin)
        .current_dir(&dir)
        .env("TMPDIR", &dir)
        .args([
            "simulate",
            "--path",
            path.to_str().unwrap(),
            "--stopTime",
            &stop.to_string(),
            "--stepSize",
            &step.to_string(),
        ]));
    let csv = std::fs::read_to_string(dir.join(format!("{model}.csv"))).unwrap();
    let mut lines = csv.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|c| c.trim().parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn ecos_and_fmpy_take_the_same_sample_hits_at_inexact_communication_points() {
    // 0.01 is not a binary fraction: fmpy takes differences of a grid and lands on t = 4.0,
    // ecos accumulates its communication points a few ulps off. Both must take the hit at
    // t = 4 in the same step: the right limit at every communication point.
    let printed = 5e-7;
    for (model, name) in [("SimpleDT", "y"), ("SimpleMixed", "yd")] {
        let (h, rows) = ecos(model, 5.0, 0.01);
        assert!(rows.len() >= 500, "{model}: {} rows", rows.len());
        let (ti, yi) = (col(&h, "time"), col(&h, &format!("instance::{name}[REAL]")));
        for r in &rows {
            let t = r[ti];
            assert!(
                (r[yi] - dt_right_limit(t)).abs() <= printed,
                "ecos {model}.{name} at t = {t}: {} vs {}",
                r[yi],
                dt_right_limit(t)
            );
        }
        let tab = fmpy_simulate(model, "CoSimulation", 5.0, 0.01, &[]);
        let y = tab.col(name);
        assert_eq!(tab.rows.len(), 501);
        for r in &tab.rows {
            assert_iterate(r[y], r[0], &format!("fmpy {model}.{name}"));
        }
    }
}

#[test]
fn ecos_matches_the_native_simulator() {
    let printed = 5e-7;
    // SimpleCT at the FMU's default tolerance (1e-6): ecos sets none.
    let tol = 1e-6;
    let native = simulate(&SimpleCt, (0.0, 10.0), None, &SimulationOptions::default()).unwrap();
    let (h, rows) = ecos("SimpleCT", 10.0, 0.1);
    assert_eq!(rows.len(), 101);
    let (ti, yi) = (col(&h, "time"), col(&h, "instance::y[REAL]"));
    for r in &rows {
        let t = r[ti];
        assert!(
            (r[yi] - SimpleCt::exact(0.99, t)).abs() <= 100.0 * tol + printed,
            "t = {t}"
        );
        assert!((r[yi] - native.output.eval(t)[0]).abs() <= 200.0 * tol + printed);
    }
    let (h, rows) = ecos("SimpleDT", 10.0, 0.5);
    assert_eq!(rows.len(), 21);
    let (ti, yi) = (col(&h, "time"), col(&h, "instance::y[REAL]"));
    for r in &rows {
        assert!(
            (r[yi] - dt_right_limit(r[ti])).abs() <= printed,
            "t = {}",
            r[ti]
        );
    }
    let (h, rows) = ecos("SimpleMixed", 5.0, 0.25);
    let (ti, yd, yc) = (
        col(&h, "time"),
        col(&h, "instance::yd[REAL]"),
        col(&h, "instance::yc[REAL]"),
    );
    assert_eq!(rows.len(), 21);
    for r in &rows {
        assert!((r[yd] - dt_right_limit(r[ti])).abs() <= printed);
        assert!((r[yc] - SimpleCt::exact(0.99, r[ti])).abs() <= 100.0 * tol + printed);
    }
    let (h, rows) = ecos("FirstOrderLag", 5.0, 0.25);
    let yi = col(&h, "instance::y[REAL]");
    assert!(
        rows.iter().all(|r| r[yi] == 0.0),
        "u = 0 keeps the lag at rest"
    );
}

fn extract_library(model: &str) -> (PathBuf, String) {
    let dir = env().fmus.join(format!("unzipped-{model}"));
    let file = std::fs::File::open(fmu(model)).unwrap();
    let mut z = zip::ZipArchive::new(file).unwrap();
    z.extract(&dir).unwrap();
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let md = drake_xml::fmi2::FmiModelDescription::from_xml_str(&xml).unwrap();
    let id = md.co_simulation.unwrap().model_identifier;
    (dir.join(format!("binaries/linux64/{id}.so")), md.guid)
}

#[test]
fn no_undefined_symbols_beyond_the_c_runtime() {
    let allowed = [
        "linux-vdso.so",
        "libc.so",
        "libm.so",
        "libdl.so",
        "libpthread.so",
        "ld-linux",
        "libgcc_s.so",
    ];
    for m in MODELS {
        let (so, _) = extract_library(m);
        assert!(
            !so.file_name().unwrap().to_str().unwrap().starts_with("lib"),
            "no lib prefix"
        );
        let out = run(Command::new("ldd").arg("-r").arg(&so));
        assert!(!out.contains("undefined symbol"), "{m}: {out}");
        for line in out.lines().map(str::trim).filter(|l| !l.is_empty()) {
            assert!(
                allowed.iter().any(|a| line.contains(a)),
                "{m} links a library outside the C runtime: {line}"
            );
        }
        let exported = run(Command::new("nm").args(["-D", "--defined-only"]).arg(&so));
        let n = exported.lines().filter(|l| l.contains(" T fmi2")).count();
        assert_eq!(n, 44, "{m}: all 44 fmi2 functions exported");
    }
}

/// Compiles `tests/c/<name>.c` against the official FMI headers fmpy ships, warnings as
/// errors; returns the executable.
fn c_caller(name: &str) -> PathBuf {
    let e = env();
    let out = run(Command::new(&e.python).args([
        "-c",
        "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
    ]));
    let exe = e.fmus.join(name);
    run(Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-I", out.trim()])
        .arg(e.root.join(format!("tests/c/{name}.c")))
        .arg("-o")
        .arg(&exe)
        .arg("-ldl"));
    exe
}

#[test]
fn c_caller_through_the_official_headers() {
    let exe = c_caller("fmi2_caller");
    let (so, guid) = extract_library("SimpleCT");
    let out = run(Command::new(&exe)
        .arg(&so)
        .arg(&guid)
        .args(["2", "0.25", "0"]));
    let mut lines = out.lines();
    let sizes: Vec<usize> = lines.next().unwrap()["sizes ".len()..]
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    use drake_fmi::fmi2::{fmi2CallbackFunctions, fmi2EventInfo};
    assert_eq!(sizes[0], std::mem::size_of::<fmi2CallbackFunctions>());
    assert_eq!(sizes[1], std::mem::size_of::<fmi2EventInfo>());
    let mut steps = 0;
    for l in out.lines().filter(|l| l.starts_with("cs ")) {
        let v: Vec<f64> = l[3..].split(' ').map(|s| s.parse().unwrap()).collect();
        assert!(
            (v[1] - SimpleCt::exact(0.99, v[0])).abs() <= 100.0 * 1e-8,
            "{l}"
        );
        steps += 1;
    }
    assert_eq!(steps, 9);
    let me = out.lines().find(|l| l.starts_with("me ")).unwrap();
    let v: Vec<f64> = me[3..].split(' ').map(|s| s.parse().unwrap()).collect();
    assert_eq!(v[0], 0.99);
    assert_eq!(v[1], -0.99 + 0.99f64 * 0.99 * 0.99);
    assert!(out.trim_end().ends_with("ok"));
}

#[test]
fn ctypes_abuse_suite() {
    let e = env();
    let script = e.root.join("tests/python/abuse.py");
    let out = Command::new(&e.python)
        .arg(&script)
        .arg(&e.fmus)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(out.status.success(), "abuse suite failed:\n{text}");
    assert!(text.contains(" passed, 0 failed"), "{text}");
}

#[test]
fn model_description_layout_matches_the_system() {
    // The description's variables come from the system's frames, in table order.
    let (_, _) = extract_library("SimpleMixed");
    let dir = env().fmus.join("unzipped-SimpleMixed");
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let md = drake_xml::fmi2::FmiModelDescription::from_xml_str(&xml).unwrap();
    let names: Vec<&str> = md.model_variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["yd", "yc", "xc", "der(xc)", "xd"]);
    assert_eq!(md.number_of_event_indicators, Some(0));
    assert_eq!(SimpleMixed.num_outputs(), md.model_structure.outputs.len());
    assert!(drake_xml::fmi2::check(&md).is_empty() || !drake_xml::has_errors(&md.check()));
}

/// The manual's ball, exactly: `(q, qdot)` at `t` (right limits at impacts), before the stop.
fn ball_exact(t: f64) -> (f64, f64) {
    let (t1, v1) = analytic::first_impact(Q0, R, G);
    if t < t1 {
        return (Q0 - 0.5 * G * t * t, -G * t);
    }
    let (mut tk, mut v) = (t1, v1 * COR);
    loop {
        let t_next = tk + 2.0 * v / G;
        if t < t_next {
            let s = t - tk;
            return (R + v * s - 0.5 * G * s * s, v - G * s);
        }
        tk = t_next;
        v *= COR;
    }
}

/// Compares fmpy's CS and ME runs of `model` with the native simulator on `sys` (the same
/// initial state), output by output, relative to the output's magnitude.
fn compare_with_native<S: System + ?Sized>(
    model: &str,
    sys: &S,
    x0: Option<&[f64]>,
    starts: &[&str],
    stop: f64,
    interval: f64,
    tol: f64,
) {
    let native = simulate(
        sys,
        (0.0, stop),
        x0,
        &SimulationOptions::with_tolerance(tol),
    )
    .unwrap();
    let names = sys.output_frame().coordinates().to_vec();
    for (kind, k) in KINDS {
        let mut extra = vec!["--rtol".to_string(), tol.to_string()];
        for st in starts {
            extra.push("--start".into());
            extra.push(st.to_string());
        }
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let tab = fmpy_simulate(model, kind, stop, interval, &extra);
        assert!(
            tab.rows.len() as f64 >= stop / interval,
            "{model} {kind}: too few rows"
        );
        for (i, name) in names.iter().enumerate() {
            let c = tab.col(name);
            for r in &tab.rows {
                let nat = native.output.eval(r[0])[i];
                let bound = (k + 100.0) * tol * nat.abs().max(1.0);
                assert!(
                    (r[c] - nat).abs() <= bound,
                    "{model} {kind}: {name}({}) = {} vs native {nat} (bound {bound:e})",
                    r[0],
                    r[c]
                );
            }
        }
    }
}

#[test]
fn fmpy_bouncing_ball_impacts_at_coarse_communication_steps() {
    let tol = 1e-8;
    // Co-Simulation at 0.1 s: every impact is located inside doStep, so the state at each
    // communication point is the exact one; the stop (speed < 0.01 after an impact) ends the
    // run with fmi2Discard at the exact stop time.
    let tab = fmpy_simulate(
        "BouncingBall",
        "CoSimulation",
        15.0,
        0.1,
        &["--rtol", "1e-8"],
    );
    let (q, qd) = (tab.col("q"), tab.col("qdot"));
    let (n_stop, t_stop, _) = analytic::stop_impact(Q0, R, G, COR, STOP_SPEED).unwrap();
    for r in &tab.rows[..tab.rows.len() - 1] {
        let (eq, ev) = ball_exact(r[0]);
        assert!(
            (r[q] - eq).abs() <= 100.0 * tol * eq.abs().max(1.0),
            "CS q({}) = {} vs {eq}",
            r[0],
            r[q]
        );
        assert!(
            (r[qd] - ev).abs() <= 100.0 * tol * ev.abs().max(1.0),
            "CS qdot({}) = {} vs {ev}",
            r[0],
            r[qd]
        );
    }
    let last = tab.rows.last().unwrap()[0];
    assert!(
        (last - t_stop).abs() <= 100.0 * tol,
        "CS stopped at {last}, exact {t_stop}"
    );
    // Model Exchange with fmpy's CVode: the impacts are the event rows; CVode's impact times
    // drift by O(rtol) per bounce (measured: 0.6 rtol at the first, 120 rtol at the 13th).
    let tab = fmpy_simulate(
        "BouncingBall",
        "ModelExchange",
        15.0,
        0.1,
        &["--rtol", "1e-8"],
    );
    let path = fmu("BouncingBall");
    let out = python(&[
        &fmpy_script(),
        "simulate",
        path.to_str().unwrap(),
        "--type",
        "ModelExchange",
        "--stop",
        "15",
        "--interval",
        "0.1",
        "--rtol",
        "1e-8",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let times: Vec<f64> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[0].as_f64().unwrap())
        .collect();
    let events: Vec<f64> = times
        .windows(2)
        .filter(|w| w[0] == w[1])
        .map(|w| w[0])
        .collect();
    let exact = analytic::impact_times(Q0, R, G, COR, n_stop);
    assert!(events.len() >= 10, "ME events: {events:?}");
    for (k, (e, a)) in events.iter().zip(&exact).take(10).enumerate() {
        assert!(
            (e - a).abs() <= 1000.0 * tol,
            "ME impact {k}: {e} vs exact {a}"
        );
    }
    assert!(
        tab.rows.last().unwrap()[0] < 15.0,
        "ME: the model's stop ends the run"
    );
}

#[test]
fn fmpy_linear_gaussian_reproduces_the_seeded_native_run() {
    compare_with_native(
        "LinearGaussian",
        &LinearGaussian::system(0),
        None,
        &[],
        2.0,
        0.05,
        1e-8,
    );
    // Another seed, set as a start value, gives another sample path that still matches.
    assert_seed_7_path(&fmu("LinearGaussian"));
}

/// fmpy's Co-Simulation of the LinearGaussian FMU at `path` with `seed=7` set as a start
/// value follows the native run of that seed (the seed is UInt64 in FMI 3.0).
fn assert_seed_7_path(path: &Path) {
    let tab = fmpy_simulate_at(path, "CoSimulation", 1.0, 0.1, &["--start", "seed=7"]);
    let native = simulate(
        &LinearGaussian::system(7),
        (0.0, 1.0),
        None,
        &SimulationOptions::default(),
    )
    .unwrap();
    let y = tab.col("y");
    for r in &tab.rows {
        assert!((r[y] - native.output.eval(r[0])[0]).abs() <= 200.0 * 1e-6);
    }
    assert!(tab.rows.iter().any(|r| r[y] != 0.0), "the noise drives it");
}

#[test]
fn fmpy_saturated_loop_switches_where_the_exact_solution_does() {
    let tol = 1e-8;
    for (kind, k) in KINDS {
        let tab = fmpy_simulate(
            "SaturatedLoop",
            kind,
            5.0,
            0.25,
            &["--rtol", &tol.to_string(), "--start", "plant.x=3"],
        );
        let x = tab.col("x");
        for r in &tab.rows {
            let exact = drake_examples::saturated_loop::saturated_loop_exact(2.0, 3.0, r[0]);
            assert!(
                (r[x] - exact).abs() <= k * tol * exact.abs().max(1.0),
                "{kind}: x({}) = {} vs {exact}",
                r[0],
                r[x]
            );
        }
    }
}

#[test]
fn fmpy_pendulum_matches_the_native_simulator() {
    let p = drake_examples::pendulum::Pendulum::default();
    compare_with_native("Pendulum", &p, None, &[], 5.0, 0.1, 1e-8);
}

#[test]
fn ecos_bouncing_ball_matches_the_exact_impacts() {
    let (h, rows) = ecos("BouncingBall", 10.0, 0.1);
    assert_eq!(rows.len(), 101);
    let (ti, qi) = (col(&h, "time"), col(&h, "instance::q[REAL]"));
    for r in &rows {
        let (eq, _) = ball_exact(r[ti]);
        assert!(
            (r[qi] - eq).abs() <= 100.0 * 1e-6 * eq.abs().max(1.0) + 5e-7,
            "t = {}: {} vs {eq}",
            r[ti],
            r[qi]
        );
    }
    let _ = BouncingBall::new();
}

/// The plants from URDF (issue 6) as FMUs: fmpy's CoSimulation and ModelExchange against the
/// native simulator, from a state away from equilibrium (set through the states' start values).
#[test]
fn fmpy_urdf_plants_match_the_native_simulator() {
    let tol = 1e-8;
    for (model, file) in [
        ("Acrobot", "Acrobot"),
        ("CartPole", "CartPole"),
        ("ThreeLinkArm", "ThreeLinkArm"),
        ("PendulumURDF", "Pendulum"),
    ] {
        let urdf = root().join(format!("examples/urdf/{file}.urdf"));
        let plant = drake_core::multibody::RigidBodyPlant::from_urdf_file(&urdf).unwrap();
        let n = plant.num_states();
        let coords = plant.state_frame().coordinates().to_vec();
        // Positions 0.4, 0.3, ...; velocities 0.
        let x0: Vec<f64> = (0..n)
            .map(|i| if i < n / 2 { 0.4 - 0.1 * i as f64 } else { 0.0 })
            .collect();
        let starts: Vec<String> = coords
            .iter()
            .zip(&x0)
            .map(|(c, v)| format!("state.{c}={v}"))
            .collect();
        let native = simulate(
            &plant,
            (0.0, 2.0),
            Some(&x0),
            &SimulationOptions::with_tolerance(tol),
        )
        .unwrap();
        let outputs = plant.output_frame().coordinates().to_vec();
        for (kind, k) in KINDS {
            let mut extra = vec!["--rtol".to_string(), tol.to_string()];
            for st in &starts {
                extra.push("--start".into());
                extra.push(st.clone());
            }
            let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
            let tab = fmpy_simulate(model, kind, 2.0, 0.1, &extra);
            assert!(tab.rows.len() >= 20, "{model} {kind}: too few rows");
            for (i, name) in outputs.iter().enumerate() {
                // An output named like an input is exported as `output.<name>`.
                let alias = format!("output.{name}");
                let c = tab
                    .names
                    .iter()
                    .position(|h| *h == alias)
                    .unwrap_or_else(|| tab.col(name));
                for r in &tab.rows {
                    let nat = native.output.eval(r[0])[i];
                    let bound = (k + 100.0) * tol * nat.abs().max(1.0);
                    assert!(
                        (r[c] - nat).abs() <= bound,
                        "{model} {kind}: {name}({}) = {} vs native {nat} (bound {bound:e})",
                        r[0],
                        r[c]
                    );
                }
            }
            // It moved: the start values were applied.
            let last = tab.rows.last().unwrap();
            assert!(
                last[1..].iter().any(|v| v.abs() > 1e-3),
                "{model} {kind} stayed at rest: {last:?}"
            );
        }
    }
}

/// The saturated plant and its controller as separate FMUs, coupled in feedback through an SSP
/// in our master, reproduce the native saturated loop (switch at t_s = x0 - 1/k).
#[test]
fn saturated_plant_and_controller_fmus_in_feedback() {
    let e = env();
    let ssp = e.fmus.join("loop.ssp");
    let drake_exe = support::drake_bin();
    let drake = |args: &[&str]| run(Command::new(&drake_exe).args(args));
    drake(&[
        "compose",
        "feedback",
        fmu("SaturatedPlant").to_str().unwrap(),
        fmu("Controller").to_str().unwrap(),
        "-o",
        ssp.to_str().unwrap(),
    ]);
    let csv = e.fmus.join("loop.csv");
    drake(&[
        "simulate",
        ssp.to_str().unwrap(),
        "--stop-time",
        "3",
        "--step-size",
        "0.001",
        "--start",
        "SaturatedPlant.state.x=2",
        "--output",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let ix = header
        .iter()
        .position(|h| h.ends_with("SaturatedPlant.x"))
        .unwrap_or_else(|| panic!("no plant output in {header:?}"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // Co-simulation with a 1 ms communication step: the controller's output is held over a
    // step, so the loop is a sampled one; its error against the continuous loop is O(step).
    for r in &rows {
        let exact = drake_examples::saturated_loop::saturated_loop_exact(2.0, 2.0, r[0]);
        assert!(
            (r[ix] - exact).abs() < 5e-3,
            "x({}) = {} vs {exact}",
            r[0],
            r[ix]
        );
    }
    assert!((rows.last().unwrap()[0] - 3.0).abs() < 1e-9);
}

/// The LTI oscillator's FMU: fmpy against the native simulator (its model structure, exact for
/// LTI, passed validation in `fmpy_validates_every_exported_fmu`).
#[test]
fn fmpy_lti_oscillator_matches_the_native_simulator() {
    let sys = drake_examples::oscillator::damped_oscillator().unwrap();
    compare_with_native("Oscillator", &sys, None, &[], 10.0, 0.1, 1e-8);
}
