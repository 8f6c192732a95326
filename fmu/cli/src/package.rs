//! Packaging: build a model's `cdylib` (release), generate its model description by calling
//! the library's own `drakeFmuWriteModelDescription` (so the description is made by exactly
//! the code that runs in the FMU), check it, and zip `<ModelName>.fmu`:
//!
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so
//! resources/...            (the crate's `resources/` folder, when it has one)
//! ```

use std::ffi::CString;
use std::io::{BufRead, BufReader, Write};
use std::os::raw::{c_char, c_int};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use drake_xml::fmi2::FmiModelDescription;

/// Errors of packaging.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// Cargo failed or produced no cdylib.
    #[error("building {manifest}: {message}")]
    Build {
        /// The manifest built.
        manifest: String,
        /// What went wrong.
        message: String,
    },
    /// The library could not be loaded or its description not generated.
    #[error("{library}: {message}")]
    Library {
        /// The shared library.
        library: String,
        /// What went wrong.
        message: String,
    },
    /// The generated model description breaks the standard's rules.
    #[error("model description of {model}: {problems}")]
    Description {
        /// The model.
        model: String,
        /// The problems found.
        problems: String,
    },
    /// Reading or writing files.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> PackageError + '_ {
    move |e| PackageError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Builds the `cdylib` of the package at `manifest` in release mode with extra environment
/// variables, and returns the path of the built shared library.
pub fn build_cdylib(
    manifest: &Path,
    package: Option<&str>,
    env: &[(&str, &str)],
) -> Result<PathBuf, PackageError> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--release",
        "--lib",
        "--message-format=json-render-diagnostics",
    ])
    .arg("--manifest-path")
    .arg(manifest);
    if let Some(p) = package {
        cmd.args(["-p", p]);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.stdout(Stdio::piped()).stderr(Stdio::inherit());
    let err = |message: String| PackageError::Build {
        manifest: manifest.display().to_string(),
        message,
    };
    let mut child = cmd
        .spawn()
        .map_err(|e| err(format!("running cargo: {e}")))?;
    let mut found = None;
    for line in BufReader::new(child.stdout.take().unwrap()).lines() {
        let line = line.map_err(|e| err(e.to_string()))?;
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(&line) else {
            continue;
        };
        if msg["reason"] != "compiler-artifact" {
            continue;
        }
        let is_cdylib = msg["target"]["crate_types"]
            .as_array()
            .is_some_and(|k| k.iter().any(|t| t == "cdylib"));
        if !is_cdylib {
            continue;
        }
        if let Some(files) = msg["filenames"].as_array() {
            for f in files.iter().filter_map(|f| f.as_str()) {
                if f.ends_with(".so") {
                    found = Some(PathBuf::from(f));
                }
            }
        }
    }
    let status = child.wait().map_err(|e| err(e.to_string()))?;
    if !status.success() {
        return Err(err(format!("cargo build failed ({status})")));
    }
    found.ok_or_else(|| {
        err("no cdylib was built: does the crate have `crate-type = [\"cdylib\"]`?".into())
    })
}

/// Generates the model description of the built library by calling its
/// `drakeFmuWriteModelDescription`, then reads it back and checks it.
pub fn generate_description(
    library: &Path,
    out: &Path,
) -> Result<(String, FmiModelDescription), PackageError> {
    generate_description_from(library, out, None)
}

/// As [`generate_description`], for the model the library reads from the resources folder
/// `resources` (a prebuilt runtime: `drakeFmuWriteModelDescriptionFrom`, whose error message
/// is returned in the [`PackageError::Library`]).
pub fn generate_description_from(
    library: &Path,
    out: &Path,
    resources: Option<&Path>,
) -> Result<(String, FmiModelDescription), PackageError> {
    let lib_err = |message: String| PackageError::Library {
        library: library.display().to_string(),
        message,
    };
    type WriteFn = unsafe extern "C" fn(*const c_char, *const c_char) -> c_int;
    type WriteFromFn = unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        *mut c_char,
        usize,
    ) -> c_int;
    // SAFETY: loading a library built by `export_fmu!`: its initialisers are Rust's std only.
    let lib = unsafe { libloading::Library::new(library) }.map_err(|e| lib_err(e.to_string()))?;
    let path = CString::new(out.to_string_lossy().as_bytes()).unwrap();
    let date = CString::new(drake_xml::format_xs_date_time(std::time::SystemTime::now())).unwrap();
    let rc = match resources {
        None => {
            // SAFETY: the symbol is defined by `export_fmu!` with exactly this signature.
            let write: libloading::Symbol<WriteFn> =
                unsafe { lib.get(b"drakeFmuWriteModelDescription\0") }.map_err(|e| {
                    lib_err(format!(
                        "{e} (is `drake_fmu_export::export_fmu!` invoked in the crate?)"
                    ))
                })?;
            // SAFETY: both arguments are valid NUL-terminated strings.
            unsafe { write(path.as_ptr(), date.as_ptr()) }
        }
        Some(res) => {
            // SAFETY: the symbol is defined by the export macros with exactly this signature.
            let write: libloading::Symbol<WriteFromFn> = unsafe {
                lib.get(b"drakeFmuWriteModelDescriptionFrom\0")
            }
            .map_err(|e| lib_err(format!("{e} (a runtime library from an older drake?)")))?;
            let res = CString::new(res.to_string_lossy().as_bytes()).unwrap();
            let mut msg = vec![0u8; 8192];
            // SAFETY: valid NUL-terminated strings and a writable buffer of the given length.
            let rc = unsafe {
                write(
                    res.as_ptr(),
                    path.as_ptr(),
                    date.as_ptr(),
                    msg.as_mut_ptr() as *mut c_char,
                    msg.len(),
                )
            };
            if rc != 0 {
                let end = msg.iter().position(|&b| b == 0).unwrap_or(msg.len());
                return Err(lib_err(String::from_utf8_lossy(&msg[..end]).into_owned()));
            }
            rc
        }
    };
    if rc != 0 {
        return Err(lib_err(
            "drakeFmuWriteModelDescription failed (its message is above)".into(),
        ));
    }
    let xml = std::fs::read_to_string(out).map_err(io(out))?;
    let md = FmiModelDescription::from_xml_str(&xml).map_err(|e| PackageError::Description {
        model: library.display().to_string(),
        problems: e.to_string(),
    })?;
    refuse_errors(&md.model_name, &md.check())?;
    Ok((xml, md))
}

/// Fails with the description's problems when any is an error (FMI 2.0 and FMI 3.0).
pub(crate) fn refuse_errors(
    model: &str,
    problems: &[drake_xml::Problem],
) -> Result<(), PackageError> {
    if drake_xml::has_errors(problems) {
        return Err(PackageError::Description {
            model: model.to_owned(),
            problems: problems
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join("; "),
        });
    }
    Ok(())
}

/// Zips an FMU from a model description, the shared library and an optional resources folder;
/// returns the path of `<out_dir>/<modelName>.fmu`.
pub fn write_fmu(
    out_dir: &Path,
    xml: &str,
    md: &FmiModelDescription,
    library: &Path,
    resources: Option<&Path>,
) -> Result<PathBuf, PackageError> {
    let id = md
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.clone())
        .or_else(|| {
            md.model_exchange
                .as_ref()
                .map(|m| m.model_identifier.clone())
        })
        .unwrap_or_else(|| md.model_name.clone());
    write_archive(
        out_dir,
        &md.model_name,
        xml,
        &format!("binaries/linux64/{id}.so"),
        library,
        resources,
    )
}

/// Zips `<out_dir>/<model_name>.fmu`: `modelDescription.xml`, the shared library (without
/// debug information, stored uncompressed) at `library_entry`, and the resources folder, if
/// any (deflated). The one archive
/// writer of FMI 2.0 and FMI 3.0 packaging.
pub fn write_archive(
    out_dir: &Path,
    model_name: &str,
    xml: &str,
    library_entry: &str,
    library: &Path,
    resources: Option<&Path>,
) -> Result<PathBuf, PackageError> {
    use zip::write::SimpleFileOptions;
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let fmu = out_dir.join(format!("{model_name}.fmu"));
    let file = std::fs::File::create(&fmu).map_err(io(&fmu))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let zerr = |e: zip::result::ZipError| PackageError::Io {
        path: fmu.display().to_string(),
        message: e.to_string(),
    };
    zip.start_file("modelDescription.xml", opts).map_err(zerr)?;
    zip.write_all(xml.as_bytes()).map_err(io(&fmu))?;
    let so = stripped(library, out_dir)?;
    // The library is stored, not deflated: every master unzips it before loading it, and
    // inflating the runtime's several megabytes was most of a load (fmpy: 30 ms against 6.5
    // ms stored); the FMU is larger on disk instead (BENCHMARKS.md).
    zip.start_file(
        library_entry,
        opts.compression_method(zip::CompressionMethod::Stored)
            .unix_permissions(0o755),
    )
    .map_err(zerr)?;
    zip.write_all(&so).map_err(io(&fmu))?;
    if let Some(res) = resources.filter(|r| r.is_dir()) {
        let mut stack = vec![res.to_path_buf()];
        while let Some(dir) = stack.pop() {
            let mut entries: Vec<_> = std::fs::read_dir(&dir)
                .map_err(io(&dir))?
                .filter_map(|e| e.ok())
                .collect();
            entries.sort_by_key(|e| e.path());
            for e in entries {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    let rel = p
                        .strip_prefix(res)
                        .unwrap()
                        .to_string_lossy()
                        .replace('\\', "/");
                    zip.start_file(format!("resources/{rel}"), opts)
                        .map_err(zerr)?;
                    zip.write_all(&std::fs::read(&p).map_err(io(&p))?)
                        .map_err(io(&fmu))?;
                }
            }
        }
    }
    zip.finish().map_err(zerr)?;
    Ok(fmu)
}

/// The shared library's bytes without debug information (`strip --strip-debug`: a release
/// build with `debug = 1` is 20-30 times larger, which masters pay for at every unzip and
/// load); the library as built when `strip` is not available.
fn stripped(library: &Path, work: &Path) -> Result<Vec<u8>, PackageError> {
    let tmp = work.join(format!(".strip-{}.so", std::process::id()));
    std::fs::copy(library, &tmp).map_err(io(&tmp))?;
    let ok = Command::new("strip")
        .arg("--strip-debug")
        .arg(&tmp)
        .status()
        .is_ok_and(|s| s.success());
    let bytes = std::fs::read(if ok { &tmp } else { library }).map_err(io(library));
    let _ = std::fs::remove_file(&tmp);
    bytes
}

/// Builds, describes and zips one model: the whole of `drake export` for one cdylib.
pub fn export(
    manifest: &Path,
    package: Option<&str>,
    env: &[(&str, &str)],
    out_dir: &Path,
    resources: Option<&Path>,
) -> Result<PathBuf, PackageError> {
    let lib = build_cdylib(manifest, package, env)?;
    package_library(&lib, out_dir, resources)
}

/// Describes and zips a built library as an FMI 2.0 FMU.
pub fn package_library(
    lib: &Path,
    out_dir: &Path,
    resources: Option<&Path>,
) -> Result<PathBuf, PackageError> {
    let tmp = out_dir.join(format!(".modelDescription-{}.xml", std::process::id()));
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let described = generate_description(lib, &tmp);
    let _ = std::fs::remove_file(&tmp);
    let (xml, md) = described?;
    write_fmu(out_dir, &xml, &md, lib, resources)
}
