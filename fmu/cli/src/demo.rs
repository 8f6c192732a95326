//! `drake demo`: the main job. Exports the example systems as FMUs, composes the saturated
//! plant and its controller in feedback (an SSP), simulates that and the bouncing ball in the
//! bundled master, and writes the results (CSV in fmpy's layout) and plots (SVG and PNG).
//!
//! ```text
//! drake demo --out-dir out
//! ```

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, Parser};

use super::{Cli, Command};

/// Arguments of `drake demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Where the FMUs, the SSP, the CSV files and the plots go.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out_dir: PathBuf,
}

/// Runs one `drake` command line.
fn drake(args: &[String]) -> anyhow::Result<()> {
    let mut argv = vec!["drake".to_string()];
    argv.extend(args.iter().cloned());
    let cli = Cli::try_parse_from(&argv).with_context(|| format!("drake {}", args.join(" ")))?;
    match cli.command {
        Command::Demo(_) => anyhow::bail!("demo does not run itself"),
        c => super::run(c).with_context(|| format!("drake {}", args.join(" "))),
    }
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Simulates `model` with `args`, writing `<name>.csv`, `<name>.svg` and `<name>.png`.
fn simulate(model: &Path, name: &str, out: &Path, args: &[&str]) -> anyhow::Result<()> {
    for (i, ext) in ["svg", "png"].iter().enumerate() {
        let mut a: Vec<String> = vec!["simulate".into(), s(model)];
        a.extend(args.iter().map(|x| x.to_string()));
        if i == 0 {
            a.extend(["--output".into(), s(&out.join(format!("{name}.csv")))]);
        }
        a.extend(["--plot".into(), s(&out.join(format!("{name}.{ext}")))]);
        drake(&a)?;
    }
    Ok(())
}

/// Runs `drake demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let out = &args.out_dir;
    let fmus = out.join("fmus");
    std::fs::create_dir_all(&fmus).with_context(|| format!("creating {}", fmus.display()))?;
    println!(
        "[demo] exporting every example as an FMU into {}",
        fmus.display()
    );
    drake(&[
        "export".into(),
        "--all".into(),
        "--out-dir".into(),
        s(&fmus),
    ])?;
    let fmu = |m: &str| fmus.join(format!("{m}.fmu"));

    // A saturated plant under a proportional controller: two FMUs coupled in feedback.
    let ssp = out.join("SaturatedLoop.ssp");
    println!(
        "[demo] composing SaturatedPlant.fmu and Controller.fmu in feedback: {}",
        ssp.display()
    );
    drake(&[
        "compose".into(),
        "feedback".into(),
        s(&fmu("SaturatedPlant")),
        s(&fmu("Controller")),
        "-o".into(),
        s(&ssp),
        "--stop-time".into(),
        "3".into(),
    ])?;
    println!("[demo] simulating the loop in the bundled master");
    simulate(
        &ssp,
        "SaturatedLoop",
        out,
        &[
            "--stop-time",
            "3",
            "--step-size",
            "0.001",
            "--start",
            "SaturatedPlant.state.x=2",
        ],
    )?;

    // The bouncing ball as Co-Simulation: impacts located inside each doStep.
    println!("[demo] simulating BouncingBall.fmu (Co-Simulation, 0.05 s communication steps)");
    simulate(
        &fmu("BouncingBall"),
        "BouncingBall",
        out,
        &["--stop-time", "13", "--step-size", "0.05"],
    )?;

    // The acrobot from URDF, swinging from 0.5 rad, as Model Exchange under our integrator.
    println!("[demo] simulating Acrobot.fmu (Model Exchange) from shoulder = 0.5 rad");
    simulate(
        &fmu("Acrobot"),
        "Acrobot",
        out,
        &[
            "--stop-time",
            "10",
            "--step-size",
            "0.01",
            "--interface",
            "me",
            "--start",
            "state.shoulder=0.5",
        ],
    )?;
    println!("[demo] results in {}", out.display());
    Ok(())
}
