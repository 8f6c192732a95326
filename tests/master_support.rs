//! Shared helpers of the master's tests (`tests/master_*.rs`): building the C fixture FMUs of
//! `tests/fixtures/fmus` with the system C compiler, the Python harness, CSV reading.
#![allow(dead_code)]
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A scratch directory for this test binary.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("master")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// How to build a fixture FMU.
#[derive(Clone, Debug, Default)]
pub struct Variant {
    /// Extra C defines (e.g. `FAIL_AT=0.5`).
    pub defines: Vec<String>,
    /// Platform folder (default linux64).
    pub platform: Option<String>,
    /// Replace the model description by this text.
    pub xml: Option<String>,
    /// Model identifier / file name suffix for the variant.
    pub tag: String,
    /// The fixture folder under `tests/fixtures` (default `fmus`: FMI 2.0; `fmus3`: FMI 3.0).
    pub folder: Option<String>,
}

static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);

/// Builds `tests/fixtures/fmus/<model>.c` into `<model><tag>.fmu` (cached per process).
pub fn fixture_fmu(model: &str, variant: &Variant) -> PathBuf {
    let key = format!("{model}{}", variant.tag);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    let map = built.get_or_insert_with(HashMap::new);
    if let Some(p) = map.get(&key) {
        return p.clone();
    }
    let src_dir = workspace()
        .join("tests/fixtures")
        .join(variant.folder.as_deref().unwrap_or("fmus"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("master-fixtures")
        .join(&key);
    let _ = std::fs::remove_dir_all(&out);
    let platform = variant.platform.clone().unwrap_or("linux64".into());
    let bin = out.join("binaries").join(&platform);
    std::fs::create_dir_all(&bin).unwrap();
    let mut cc = Command::new(std::env::var("CC").unwrap_or("cc".into()));
    cc.args(["-shared", "-fPIC", "-O2", "-Wall", "-o"])
        .arg(bin.join(format!("{model}.so")))
        .arg(src_dir.join(format!("{model}.c")))
        .arg("-lm");
    for d in &variant.defines {
        cc.arg(format!("-D{d}"));
    }
    let st = cc.status().expect("running the C compiler");
    assert!(st.success(), "compiling {model}.c failed");
    let xml = match &variant.xml {
        Some(x) => x.clone(),
        None => std::fs::read_to_string(src_dir.join(format!("{model}.xml"))).unwrap(),
    };
    std::fs::write(out.join("modelDescription.xml"), xml).unwrap();
    let fmu = out.with_extension("fmu");
    zip_dir(&out, &fmu);
    map.insert(key, fmu.clone());
    fmu
}

/// The FMI 3.0 fixture FMU `model` (`tests/fixtures/fmus3`, binaries in `x86_64-linux`).
pub fn fmu3(model: &str) -> PathBuf {
    fixture_fmu(
        model,
        &Variant {
            platform: Some("x86_64-linux".into()),
            folder: Some("fmus3".into()),
            tag: "-fmi3".into(),
            ..Variant::default()
        },
    )
}

/// The plain fixture FMU `model`.
pub fn fmu(model: &str) -> PathBuf {
    fixture_fmu(model, &Variant::default())
}

/// Zips the contents of `dir` into `out`.
pub fn zip_dir(dir: &Path, out: &Path) {
    let f = std::fs::File::create(out).unwrap();
    let mut z = zip::ZipWriter::new(f);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut stack = vec![dir.to_path_buf()];
    let mut files = Vec::new();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files.sort();
    for p in files {
        let rel = p
            .strip_prefix(dir)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        z.start_file(rel, opts).unwrap();
        z.write_all(&std::fs::read(&p).unwrap()).unwrap();
    }
    z.finish().unwrap();
}

/// The Python interpreter of the harness (`$DRAKE_PYTHON`, else `target/pyenv/bin/python`),
/// or `None` (with a note) when it is not installed. In CI `scripts/test.sh` installs it and
/// sets `DRAKE_PYTHON`, so a missing interpreter there is a failure.
pub fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("DRAKE_PYTHON") {
        let p = PathBuf::from(p);
        assert!(p.exists(), "DRAKE_PYTHON={} does not exist", p.display());
        return Some(p);
    }
    let p = workspace().join("target/pyenv/bin/python");
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "note: no Python harness (run scripts/python-env.sh); skipping the cross-tool part"
        );
        None
    }
}

/// Runs `python -c code args...` and returns stdout; panics with stderr on failure.
pub fn run_python(python: &Path, code: &str, args: &[&str]) -> String {
    let out = Command::new(python)
        .arg("-c")
        .arg(code)
        .args(args)
        .output()
        .expect("running python");
    assert!(
        out.status.success(),
        "python failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The ecos binary of the harness, if installed.
pub fn ecos() -> Option<PathBuf> {
    let py = python()?;
    let out = run_python(
        &py,
        "import ecospy, pathlib; print(sorted(p for p in pathlib.Path(ecospy.__file__).parent.rglob('ecos') if p.is_file())[0])",
        &[],
    );
    Some(PathBuf::from(out.trim()))
}

/// A CSV table: header and rows of numbers.
#[derive(Debug, Clone)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads a CSV file with one header line (quotes stripped).
    pub fn read(path: &Path) -> Table {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
        Self::parse(&text)
    }

    /// Parses CSV text.
    pub fn parse(text: &str) -> Table {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(|s| s.trim().trim_matches('"').to_string())
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|s| s.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Table { header, rows }
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Vec<f64> {
        let k = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column '{name}' in {:?}", self.header));
        self.rows.iter().map(|r| r[k]).collect()
    }
}

/// The `drake` binary of this build with the prebuilt FMU runtimes next to it (built by one
/// cargo call on first use, so `drake export` finds the runtimes). The call is the one of
/// `scripts/test.sh`'s build step (and `scripts/python-package.sh`), so there it finds them
/// fresh: drake-python is selected so that the features of the shared dependencies are those
/// of `cargo test --workspace` (without it, drake-core would be compiled a second time), with
/// `PYO3_BUILD_EXTENSION_MODULE` as maturin builds it (no libpython link).
pub fn drake_bin() -> PathBuf {
    static BUILT: Mutex<bool> = Mutex::new(false);
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap().to_path_buf();
    let p = dir.join("drake");
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !*built {
        let release = dir.file_name().is_some_and(|n| n == "release");
        let mut c = Command::new(std::env::var("CARGO").unwrap_or("cargo".into()));
        c.args([
            "build",
            "--quiet",
            "-p",
            "drake-cli",
            "-p",
            "drake-fmu-runtime-cdylib",
            "-p",
            "drake-fmu-composite",
            "-p",
            "drake-python",
        ])
        .env("PYO3_BUILD_EXTENSION_MODULE", "1");
        if release {
            c.arg("--release");
        }
        if let Some(target) = dir.parent() {
            c.env("CARGO_TARGET_DIR", target);
        }
        let st = c
            .current_dir(workspace())
            .status()
            .expect("cargo build drake");
        assert!(st.success(), "building the drake binary failed");
        *built = true;
    }
    p
}

/// Runs the built `drake` with `args`; returns (success, stdout, stderr).
pub fn drake(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(drake_bin()).args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Runs `drake args` (backtraces off, as users see errors) and returns its whole output.
pub fn drake_output(args: &[&str]) -> std::process::Output {
    Command::new(drake_bin())
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap()
}

/// A finished command's stdout then stderr, as text.
pub fn output_text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `drake args`, which must succeed, and parses its stdout as JSON (the analysis and
/// design commands).
pub fn drake_json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = drake(args);
    assert!(ok, "drake {}:\n{out}\n{err}", args.join(" "));
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("drake {}: {e}\n{out}", args.join(" ")))
}

/// fmpy's `validate_fmu` finds no problem in `fmu`.
pub fn validated_by_fmpy(py: &Path, fmu: &Path) {
    let out = run_python(
        py,
        "import sys\nfrom fmpy.validation import validate_fmu\nprint(repr(validate_fmu(sys.argv[1])))",
        &[fmu.to_str().unwrap()],
    );
    assert_eq!(out.trim(), "[]", "fmpy validation of {}", fmu.display());
}

/// A path as the `&str` argument of a command.
pub fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `drake export args --out-dir dir`, which must succeed; returns the path of the one FMU
/// written (the last line of its output).
pub fn export(dir: &Path, args: &[&str]) -> PathBuf {
    let mut a = vec!["export"];
    a.extend_from_slice(args);
    a.extend(["--out-dir", dir.to_str().unwrap()]);
    let (ok, out, err) = drake(&a);
    assert!(ok, "drake {}:\n{out}\n{err}", a.join(" "));
    let line = out.lines().last().unwrap();
    PathBuf::from(line.split(" (").next().unwrap())
}
