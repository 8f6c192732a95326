//! `cargo run --release -p drake-fmu-bench`: prints a table of
//!
//! - the cost of one `fmi2DoStep` seen from a C caller (`c/bench_caller.c`, only the calls
//!   are timed) on a trivial model (SimpleCT), on our BouncingBall, and on the same ball
//!   written in plain C the way the Reference-FMUs write models (`c/bouncing_ball.c`: fixed
//!   1 ms forward Euler, events detected at solver-step ends);
//! - fmpy's `simulate_fmu` wall time (Co-Simulation and Model Exchange) on both balls, and the
//!   cost per output step without the fixed cost of loading;
//! - each ball's error at t = 10 s against the exact solution (event accuracy);
//! - the same for the FMI 3.0 exports of the same binaries (`c/bench_caller3.c`: ns per
//!   fmi3DoStep; fmpy per output step), beside the FMI 2.0 numbers, and both versions paired
//!   in one process (`c/bench_caller23.c`: the quartiles of the per-run fmi3 / fmi2 ratio);
//! - the prebuilt runtime against the same models compiled each as its own cdylib: export
//!   time, FMU size, load time, fmi2DoStep cost (`BENCH_RUNTIME_ONLY=1` runs only this).
//!
//! Needs `cc`, and target/pyenv (scripts/python-env.sh) for fmpy and its C headers.
//! Environment: DRAKE_PYTHON (the interpreter), BENCH_RUNS (C caller runs, default 50).

#![forbid(unsafe_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// The manual's ball, exactly (before its stop at 12.18 s).
fn ball_exact(t: f64) -> f64 {
    let (g, q0, r, cor): (f64, f64, f64, f64) = (9.81, 10.0, 1.0, 0.8);
    let t1 = (2.0 * (q0 - r) / g).sqrt();
    if t < t1 {
        return q0 - 0.5 * g * t * t;
    }
    let (mut tk, mut v) = (t1, g * t1 * cor);
    loop {
        let next = tk + 2.0 * v / g;
        if t < next {
            let s = t - tk;
            return r + v * s - 0.5 * g * s * s;
        }
        tk = next;
        v *= cor;
    }
}

fn guid_of(xml: &str) -> String {
    let i = xml.find("guid=\"").expect("guid") + 6;
    xml[i..i + xml[i..].find('"').unwrap()].to_string()
}

fn token_of(xml: &str) -> String {
    let i = xml
        .find("instantiationToken=\"")
        .expect("instantiationToken")
        + 20;
    xml[i..i + xml[i..].find('"').unwrap()].to_string()
}

/// Unzips an FMU; returns its library and its GUID (FMI 2.0) or token (FMI 3.0).
fn unzip(fmu: &Path, dir: &Path) -> (PathBuf, String) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    z.extract(dir).unwrap();
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let fmi3 = xml.contains("fmiVersion=\"3.0\"");
    let platform = if fmi3 { "x86_64-linux" } else { "linux64" };
    let so = std::fs::read_dir(dir.join("binaries").join(platform))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    (so, if fmi3 { token_of(&xml) } else { guid_of(&xml) })
}

/// The FMU's resources folder as a file: URI, from the path of its binary
/// (`<dir>/binaries/linux64/<id>.so`).
fn resources_uri(so: &Path) -> String {
    let dir = so.parent().unwrap().parent().unwrap().parent().unwrap();
    format!("file://{}", dir.join("resources").display())
}

/// ns per fmi2DoStep, the final output and the load time (µs) from the C caller.
fn do_steps(caller: &Path, so: &Path, guid: &str, h: f64, runs: usize) -> (f64, f64, f64) {
    let out = run(Command::new(caller).arg(so).args([
        guid,
        &h.to_string(),
        "10",
        &runs.to_string(),
        "0",
        &resources_uri(so),
    ]));
    let f: Vec<&str> = out.split_whitespace().collect();
    (
        f[3].parse().unwrap(),
        f[7].parse().unwrap(),
        f[9].parse().unwrap(),
    )
}

/// Median of three runs of `f`.
fn median3(mut f: impl FnMut() -> f64) -> (f64, f64, f64) {
    let mut v = [f(), f(), f()];
    v.sort_by(f64::total_cmp);
    (v[1], v[0], v[2])
}

/// The prebuilt runtime against the same models compiled each as its own cdylib: export
/// time, FMU size, load time and fmi2DoStep cost (medians of three runs, with their range).
fn runtime_vs_compiled(root: &Path, drake: &Path, work: &Path, caller: &Path, runs: usize) {
    let rt = work.join("runtime");
    let comp = work.join("compiled");
    std::fs::create_dir_all(&comp).unwrap();
    let timed = |args: &[&str]| {
        let t0 = std::time::Instant::now();
        run(Command::new(drake).args(args));
        t0.elapsed().as_secs_f64()
    };
    let urdf = root.join("examples/urdf/Acrobot.urdf");
    let (t_urdf, lo_u, hi_u) = median3(|| {
        timed(&[
            "export",
            urdf.to_str().unwrap(),
            "--out-dir",
            rt.to_str().unwrap(),
        ])
    });
    let n_all = run(Command::new(drake).args(["export", "--list"]))
        .lines()
        .count();
    let (t_all, lo_a, hi_a) =
        median3(|| timed(&["export", "--all", "--out-dir", rt.to_str().unwrap()]));
    println!("\n### drake export through the prebuilt runtime (median of 3, range)\n");
    println!("| command | wall time (s) | per FMU (s) |");
    println!("|---|---|---|");
    println!("| `drake export Acrobot.urdf` | {t_urdf:.2} ({lo_u:.2}-{hi_u:.2}) | {t_urdf:.2} |");
    println!(
        "| `drake export --all` ({n_all} FMUs) | {t_all:.2} ({lo_a:.2}-{hi_a:.2}) | {:.2} |",
        t_all / n_all as f64
    );
    println!("\n### Runtime FMU vs the same model compiled as its own cdylib (fmu/models)\n");
    println!("| model | FMU size runtime / compiled (kB) | load + instantiate runtime / compiled (µs) | ns per fmi2DoStep (h = 0.01) runtime / compiled | ratio (range over 3) |");
    println!("|---|---|---|---|---|");
    for model in ["BouncingBall", "Pendulum", "Acrobot"] {
        let dir = comp.join(model);
        std::fs::create_dir_all(&dir).unwrap();
        eprintln!("compiling {model} as its own cdylib (fmu/models, cargo)...");
        run(Command::new(drake)
            .env("DRAKE_FMU_MODEL", model)
            .args(["export", "--manifest-path"])
            .arg(root.join("fmu/models/Cargo.toml"))
            .arg("--out-dir")
            .arg(&dir));
        let fr = rt.join(format!("{model}.fmu"));
        let fc = dir.join(format!("{model}.fmu"));
        let size = |p: &Path| std::fs::metadata(p).unwrap().len() as f64 / 1024.0;
        let (so_r, g_r) = unzip(&fr, &work.join(format!("u-rt-{model}")));
        let (so_c, g_c) = unzip(&fc, &work.join(format!("u-c-{model}")));
        let mut ratios = Vec::new();
        let (mut ns_r, mut ns_c, mut l_r, mut l_c) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..3 {
            let (a, _, la) = do_steps(caller, &so_r, &g_r, 0.01, runs);
            let (b, _, lb) = do_steps(caller, &so_c, &g_c, 0.01, runs);
            ratios.push(a / b);
            ns_r.push(a);
            ns_c.push(b);
            l_r.push(la);
            l_c.push(lb);
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[1]
        };
        let (lo, hi) = (
            ratios.iter().cloned().fold(f64::INFINITY, f64::min),
            ratios.iter().cloned().fold(0.0, f64::max),
        );
        println!(
            "| {model} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} ({lo:.2}-{hi:.2}) |",
            size(&fr),
            size(&fc),
            med(&mut l_r),
            med(&mut l_c),
            med(&mut ns_r),
            med(&mut ns_c),
            med(&mut ratios)
        );
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = root.canonicalize().unwrap();
    let python = std::env::var_os("DRAKE_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/pyenv/bin/python"));
    let runs: usize = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(50);
    let work = std::env::temp_dir().join(format!("drake-fmu-bench-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let headers = PathBuf::from(
        run(Command::new(&python).args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ]))
        .trim(),
    );
    let here = root.join("benchmarks/fmu/c");

    eprintln!("building drake and the FMU runtimes...");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(Command::new(&cargo).current_dir(&root).args([
        "build",
        "--quiet",
        "--release",
        "-p",
        "drake-cli",
        "-p",
        "drake-fmu-runtime-cdylib",
        "-p",
        "drake-fmu-composite",
    ]));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let drake = target.join("release/drake");
    eprintln!("exporting our FMUs (drake export, the prebuilt runtime)...");
    run(Command::new(&drake)
        .args([
            "export",
            "SimpleCT",
            "BouncingBall",
            "--fmi-version",
            "2,3",
            "--out-dir",
        ])
        .arg(&work));

    eprintln!("building the C ball and the C caller...");
    let c_so = work.join("BouncingBallC.so");
    run(Command::new("cc")
        .args(["-O2", "-fPIC", "-shared", "-I"])
        .arg(&headers)
        .arg(here.join("bouncing_ball.c"))
        .arg("-o")
        .arg(&c_so));
    let c_fmu = work.join("BouncingBallC.fmu");
    {
        let mut z = zip::ZipWriter::new(std::fs::File::create(&c_fmu).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        z.start_file("modelDescription.xml", o).unwrap();
        z.write_all(&std::fs::read(here.join("modelDescription.xml")).unwrap())
            .unwrap();
        z.start_file("binaries/linux64/BouncingBallC.so", o)
            .unwrap();
        z.write_all(&std::fs::read(&c_so).unwrap()).unwrap();
        z.finish().unwrap();
    }
    let caller = work.join("bench_caller");
    let caller3 = work.join("bench_caller3");
    let caller23 = work.join("bench_caller23");
    for (src, exe) in [
        ("bench_caller.c", &caller),
        ("bench_caller3.c", &caller3),
        ("bench_caller23.c", &caller23),
    ] {
        run(Command::new("cc")
            .args(["-O2", "-I"])
            .arg(&headers)
            .arg(here.join(src))
            .arg("-o")
            .arg(exe)
            .arg("-ldl"));
    }

    if std::env::var_os("BENCH_RUNTIME_ONLY").is_some() {
        runtime_vs_compiled(&root, &drake, &work, &caller, runs);
        return;
    }
    let (ct_so, ct_guid) = unzip(&work.join("SimpleCT.fmu"), &work.join("ct"));
    let (bb_so, bb_guid) = unzip(&work.join("BouncingBall.fmu"), &work.join("bb"));
    let c_guid = guid_of(&std::fs::read_to_string(here.join("modelDescription.xml")).unwrap());
    let (ct3_so, ct3_token) = unzip(&work.join("fmi3/SimpleCT.fmu"), &work.join("ct3"));
    let (bb3_so, bb3_token) = unzip(&work.join("fmi3/BouncingBall.fmu"), &work.join("bb3"));
    let doc = |so: &Path, guid: &str, h: f64| -> (f64, f64) {
        let (ns, y, _) = do_steps(&caller, so, guid, h, runs);
        (ns, y)
    };
    // The output value reference is 1 in FMI 3.0 (after time); FMI 3.0 takes a resource
    // path, not a URI.
    let doc3 = |so: &Path, token: &str, h: f64| -> (f64, f64) {
        let res = resources_uri(so);
        let out = run(Command::new(&caller3).arg(so).args([
            token,
            &h.to_string(),
            "10",
            &runs.to_string(),
            "1",
            res.trim_start_matches("file://"),
        ]));
        let f: Vec<&str> = out.split_whitespace().collect();
        (f[3].parse().unwrap(), f[7].parse().unwrap())
    };

    println!("### fmi2DoStep from a C caller (0 to 10 s, {runs} runs, only the calls timed)\n");
    println!("| model | communication step | ns per fmi2DoStep | q(10) error |");
    println!("|---|---|---|---|");
    for h in [0.01, 0.1] {
        let (ns, _) = doc(&ct_so, &ct_guid, h);
        println!("| SimpleCT (ours, trivial) | {h} s | {ns:.0} | - |");
        let (ns, q) = doc(&bb_so, &bb_guid, h);
        println!(
            "| BouncingBall (ours: adaptive, events located) | {h} s | {ns:.0} | {:.1e} |",
            (q - ball_exact(10.0)).abs()
        );
        let (ns, q) = doc(&c_so, &c_guid, h);
        println!(
            "| BouncingBallC (plain C: 1 ms Euler, events at step ends) | {h} s | {ns:.0} | {:.1e} |",
            (q - ball_exact(10.0)).abs()
        );
    }

    println!("\n### FMI 3.0 beside FMI 2.0: the same binaries (ns per DoStep from a C caller)\n");
    println!("| model | communication step | fmi2DoStep (ns) | fmi3DoStep (ns) | fmi3 / fmi2 | q(10) FMI 2.0 - FMI 3.0 |");
    println!("|---|---|---|---|---|---|");
    for h in [0.01, 0.1] {
        let (a, _) = doc(&ct_so, &ct_guid, h);
        let (b, _) = doc3(&ct3_so, &ct3_token, h);
        println!("| SimpleCT | {h} s | {a:.0} | {b:.0} | {:.2} | - |", b / a);
        let (a, qa) = doc(&bb_so, &bb_guid, h);
        let (b, qb) = doc3(&bb3_so, &bb3_token, h);
        println!(
            "| BouncingBall | {h} s | {a:.0} | {b:.0} | {:.2} | {:.1e} |",
            b / a,
            (qa - qb).abs()
        );
    }

    println!(
        "\n### FMI 3.0 against FMI 2.0 paired in one process (10 x BENCH_RUNS runs, order alternating)\n"
    );
    println!("| model | communication step | fmi3 / fmi2 per run: median (quartiles) | fastest run fmi2DoStep / fmi3DoStep (ns) |");
    println!("|---|---|---|---|");
    // One library (the FMI 2.0 archive's: the same binary), each version's resources.
    for (m, so, guid, so3, token) in [
        ("SimpleCT", &ct_so, &ct_guid, &ct3_so, &ct3_token),
        ("BouncingBall", &bb_so, &bb_guid, &bb3_so, &bb3_token),
    ] {
        for h in [0.01, 0.1] {
            let out = run(Command::new(&caller23).arg(so).args([
                guid.as_str(),
                token.as_str(),
                &resources_uri(so),
                resources_uri(so3).trim_start_matches("file://"),
                &h.to_string(),
                &(10 * runs).to_string(),
            ]));
            let f: Vec<&str> = out.split_whitespace().collect();
            println!(
                "| {m} | {h} s | {} ({}-{}) | {} / {} |",
                f[1], f[3], f[5], f[8], f[10]
            );
        }
    }

    println!(
        "\n### fmpy simulate_fmu wall time (output every 1 ms, best of 3)\n\n\
         Per step = (time to 10 s - time to 1 s) / 9000: the cost of one output step without\n\
         the fixed cost (unzip, load, parse, instantiate).\n"
    );
    println!("| FMU | interface | wall time to 10 s (ms) | fixed cost (ms) | µs per output step |");
    println!("|---|---|---|---|---|");
    let script = r#"
import sys, time
from fmpy import simulate_fmu
path, kind = sys.argv[1], sys.argv[2]
out = []
for stop in (1.0, 10.0):
    best = 1e9
    for _ in range(3):
        t0 = time.perf_counter()
        simulate_fmu(path, fmi_type=kind, stop_time=stop, output_interval=0.001, output=['q'])
        best = min(best, time.perf_counter() - t0)
    out.append(best)
print(out[0], out[1])
"#;
    let mut ratio = Vec::new();
    for kind in ["CoSimulation", "ModelExchange"] {
        let mut per_step = Vec::new();
        for (name, fmu) in [
            ("BouncingBall (ours)", work.join("BouncingBall.fmu")),
            ("BouncingBallC (plain C)", c_fmu.clone()),
            (
                "BouncingBall (ours, FMI 3.0)",
                work.join("fmi3/BouncingBall.fmu"),
            ),
        ] {
            let out = run(Command::new(&python)
                .args(["-c", script])
                .arg(&fmu)
                .arg(kind));
            let v: Vec<f64> = out.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let step = (v[1] - v[0]) / 9000.0;
            let fixed = v[0] - 1000.0 * step;
            println!(
                "| {name} | {kind} | {:.1} | {:.1} | {:.1} |",
                1e3 * v[1],
                1e3 * fixed,
                1e6 * step
            );
            per_step.push(step);
        }
        ratio.push((kind, per_step[0] / per_step[1], per_step[2] / per_step[0]));
    }
    println!();
    for (kind, r, r3) in ratio {
        println!(
            "fmpy {kind}: time per output step, ours / plain C = {r:.2}; ours FMI 3.0 / FMI 2.0 = {r3:.2}"
        );
    }
    // Where the FMI 3.0 difference under fmpy comes from: fmpy's own doStep wrapper
    // (FMU2Slave.doStep against FMU3Slave.doStep, which also passes four output pointers),
    // on the same binary, 9000 steps of 1 ms, best of 3.
    let wrap = r#"
import sys, time, shutil
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
def run(path, three):
    md = read_model_description(path); d = extract(path)
    cls = FMU3Slave if three else FMU2Slave
    f = cls(guid=md.instantiationToken if three else md.guid, unzipDirectory=d,
            modelIdentifier=md.coSimulation.modelIdentifier)
    f.instantiate()
    if three:
        f.enterInitializationMode(startTime=0)
    else:
        f.setupExperiment(startTime=0); f.enterInitializationMode()
    f.exitInitializationMode()
    t = 0.0; t0 = time.perf_counter()
    for _ in range(9000):
        f.doStep(t, 1e-3); t += 1e-3
    dt = (time.perf_counter() - t0) / 9000
    f.terminate(); f.freeInstance(); shutil.rmtree(d, ignore_errors=True)
    return dt
print(min(run(sys.argv[1], False) for _ in range(3)), min(run(sys.argv[2], True) for _ in range(3)))
"#;
    let out = run(Command::new(&python)
        .args(["-c", wrap])
        .arg(work.join("BouncingBall.fmu"))
        .arg(work.join("fmi3/BouncingBall.fmu")));
    let v: Vec<f64> = out.split_whitespace().map(|x| x.parse().unwrap()).collect();
    println!(
        "fmpy's doStep alone (FMU2Slave / FMU3Slave, our ball at 1 ms): {:.2} / {:.2} us ({:.2}x)",
        1e6 * v[0],
        1e6 * v[1],
        v[1] / v[0]
    );
    runtime_vs_compiled(&root, &drake, &work, &caller, runs);
    let _ = std::fs::remove_dir_all(&work);
}
