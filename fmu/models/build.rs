//! Picks the model named by `DRAKE_FMU_MODEL` (default: the first) from `models.txt` and
//! writes the `export_fmu!` line for it into `$OUT_DIR/model.rs`.

use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-env-changed=DRAKE_FMU_MODEL");
    println!("cargo:rerun-if-changed=models.txt");
    let table = fs::read_to_string("models.txt").expect("models.txt");
    let rows: Vec<Vec<String>> = table
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    let wanted = env::var("DRAKE_FMU_MODEL").ok();
    let row = match &wanted {
        Some(name) => rows.iter().find(|r| &r[0] == name).unwrap_or_else(|| {
            panic!(
                "DRAKE_FMU_MODEL={name} is not in models.txt (known: {})",
                rows.iter()
                    .map(|r| r[0].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }),
        None => &rows[0],
    };
    assert!(
        row.len() >= 3,
        "models.txt: row {:?} needs 3 or 4 columns",
        row
    );
    let mut code = format!(
        "drake_fmu_export::export_fmu!({}, {}, drake_fmu_export::FmuOptions {{ model_name: Some({:?}.to_string()), ..{} }});\n",
        row[1],
        row[2],
        row[0],
        row.get(3)
            .map(String::as_str)
            .unwrap_or("drake_fmu_export::FmuOptions::default()")
    );
    code.push_str(&format!(
        "/// The model this build exports.\npub const MODEL: &str = {:?};\n",
        row[0]
    ));
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("model.rs");
    fs::write(out, code).unwrap();
}
