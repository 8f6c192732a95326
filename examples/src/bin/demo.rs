//! The native part of the main job: simulate the example systems and write their trajectories
//! (CSV in fmpy's layout) and plots (SVG and PNG) into an output folder.
//!
//! `demo [OUT_DIR]` (default `out`).

#![forbid(unsafe_code)]

use drake_core::{simulate, PlotOptions, PlotStyle, SimulationOptions, System};
use drake_examples::saturated_loop::{saturated_loop, saturated_sine};
use drake_examples::{SimpleCt, SimpleDt, SimpleMixed};
use std::path::Path;

fn run(
    name: &str,
    sys: &dyn System,
    tspan: (f64, f64),
    x0: Option<&[f64]>,
    out: &Path,
    style: PlotStyle,
) -> Result<(), String> {
    let opts = SimulationOptions::with_tolerance(1e-10);
    let sim = simulate(sys, tspan, x0, &opts).map_err(|e| format!("{name}: {e}"))?;
    let csv = out.join(format!("{name}.csv"));
    sim.output
        .write_csv(&csv, None)
        .map_err(|e| e.to_string())?;
    sim.state
        .write_csv(out.join(format!("{name}_state.csv")), None)
        .map_err(|e| e.to_string())?;
    for ext in ["svg", "png"] {
        let plot = PlotOptions {
            title: format!("{name}: output"),
            style: style.clone(),
            ..Default::default()
        };
        sim.output
            .plot(out.join(format!("{name}.{ext}")), &plot)
            .map_err(|e| e.to_string())?;
    }
    println!(
        "{name:<16} t = [{}, {}]  steps {:>5}  events {:>3}  updates {:>3}  -> {}",
        tspan.0,
        sim.final_time,
        sim.stats.steps,
        sim.stats.events,
        sim.stats.discrete_updates,
        csv.display()
    );
    Ok(())
}

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "out".into());
    let out = Path::new(&out);
    if let Err(e) = std::fs::create_dir_all(out) {
        eprintln!("cannot create {}: {e}", out.display());
        std::process::exit(1);
    }
    let all = PlotStyle::Time(Vec::new());
    let result = (|| -> Result<(), String> {
        // The manual's Examples 1-3 from its conditions ([0, 10], x0 = 0.99).
        run("SimpleCT", &SimpleCt, (0.0, 10.0), None, out, all.clone())?;
        run("SimpleDT", &SimpleDt, (0.0, 10.0), None, out, all.clone())?;
        run(
            "SimpleMixed",
            &SimpleMixed,
            (0.0, 10.0),
            None,
            out,
            all.clone(),
        )?;
        // Saturation located as zero crossings, open and closed loop.
        run(
            "SaturatedSine",
            &saturated_sine().map_err(|e| e.to_string())?,
            (0.0, 4.0 * std::f64::consts::PI),
            None,
            out,
            all.clone(),
        )?;
        run(
            "SaturatedLoop",
            &saturated_loop(5.0).map_err(|e| e.to_string())?,
            (0.0, 3.0),
            Some(&[-1.0, 2.0]),
            out,
            all.clone(),
        )?;
        Ok(())
    })();
    if let Err(e) = result {
        eprintln!("demo failed: {e}");
        std::process::exit(1);
    }
}
