//! `drake animate`: simulates an example passively and writes a movie (animated GIF or SVG).
//!
//! ```text
//! drake animate Acrobot --stop-time 10 -o acrobot.gif      # a URDF of examples/urdf
//! drake animate --urdf my_robot.urdf --plane yz -o robot.svg
//! drake animate BouncingBall --stop-time 5 -o ball.gif     # via the examples' animate tool
//! drake animate Acrobot --trajectory loop.csv -o loop.gif  # a recorded run (e.g. of an SSP)
//! ```
//!
//! With `--trajectory` a URDF plant is not simulated: the CSV (fmpy's layout, as `drake
//! simulate` and fmpy write it) is played back. Each state coordinate of the plant
//! (`shoulder`, `elbow_dot`, ...) is read from the column of that name, or else from the one
//! column ending in `.<name>` (a component's output in an SSP's result, e.g.
//! `Acrobot.shoulder`; `--component Acrobot` chooses among several).
//!
//! URDF plants (any `examples/urdf/<NAME>.urdf` of the workspace, or `--urdf PATH`) are
//! animated here with [`drake_core::visualization::animate_urdf`]. Other names (the
//! hand-written examples: `BouncingBall`, `PendulumPlant`) are handed to the examples crate's
//! `animate` binary (`cargo run --release -p drake-examples --bin animate` in the workspace),
//! which knows every example; the first such run builds it.

use std::path::PathBuf;
use std::process::Command;

use anyhow::{bail, Context};
use clap::Args;

use drake_core::identification::CsvTable;
use drake_core::multibody::RigidBodyPlant;
use drake_core::visualization::{animate_urdf, play_to_file, AnimationOptions, Plane, Visualizer};
use drake_core::{System, Trajectory};

/// The recorded state of `plant` in `table` (see the module docs): one column per state
/// coordinate, as a trajectory in the plant's output frame (piecewise linear; a repeated time,
/// an event row, is a jump).
fn recorded_state(
    plant: &RigidBodyPlant,
    table: &CsvTable,
    component: Option<&str>,
    file: &std::path::Path,
) -> anyhow::Result<Trajectory> {
    let frame = plant.output_frame();
    let mut idx = Vec::with_capacity(frame.dim());
    for c in frame.coordinates() {
        let found: Vec<usize> = match component {
            Some(comp) => {
                let want = format!("{comp}.{c}");
                table
                    .names
                    .iter()
                    .position(|n| *n == want)
                    .into_iter()
                    .collect()
            }
            None => match table.names.iter().position(|n| n == c) {
                Some(i) => vec![i],
                None => (0..table.names.len())
                    .filter(|&i| table.names[i].ends_with(&format!(".{c}")))
                    .collect(),
            },
        };
        match found[..] {
            [i] => idx.push(i),
            [] => bail!(
                "{}: no column for the state '{c}' of {}{} (columns: {})",
                file.display(),
                plant.name(),
                component.map_or(String::new(), |k| format!(" in component {k}")),
                table.names.join(", ")
            ),
            _ => bail!(
                "{}: several columns end in '.{c}' ({}): choose one with --component",
                file.display(),
                found
                    .iter()
                    .map(|&i| table.names[i].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
    let rows: Vec<Vec<f64>> = table
        .values
        .iter()
        .map(|r| idx.iter().map(|&j| r[j]).collect())
        .collect();
    Trajectory::from_samples(frame, &table.time, &rows, false)
        .with_context(|| format!("the recorded state in {}", file.display()))
}

/// Arguments of `drake animate`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct AnimateArgs {
    /// The example: a URDF of examples/urdf by file stem (Acrobot, CartPole, FourBar, Iiwa7,
    /// Pendulum, ThreeLinkArm) or a hand-written example (BouncingBall, PendulumPlant).
    pub name: Option<String>,
    /// Animate this URDF file instead of a named example.
    #[arg(long, value_name = "PATH")]
    pub urdf: Option<PathBuf>,
    /// Simulated time span [0, T] in seconds (default 10; with --trajectory, the CSV's span).
    #[arg(long, value_name = "T")]
    pub stop_time: Option<f64>,
    /// Play this recorded run (a CSV in fmpy's layout) instead of simulating (URDF plants).
    #[arg(long, value_name = "FILE.csv")]
    pub trajectory: Option<PathBuf>,
    /// With --trajectory: read the columns `<COMPONENT>.<state>` (an SSP component's name).
    #[arg(long, value_name = "NAME")]
    pub component: Option<String>,
    /// The movie file: .gif or .svg (default `<name>.gif`).
    #[arg(short = 'o', long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Image size in pixels, WxH.
    #[arg(long, value_name = "WxH", default_value = "640x480")]
    pub size: String,
    /// Initial state, comma-separated (default: the example's, or 0.5 rad on every revolute
    /// joint of a URDF plant).
    #[arg(long, value_name = "a,b,...", allow_hyphen_values = true)]
    pub x0: Option<String>,
    /// Projection plane of URDF plants: xz, yz or xy.
    #[arg(long, default_value = "xz")]
    pub plane: String,
    /// Pace the writing at this multiple of real time (default: as fast as possible).
    #[arg(long)]
    pub rate: Option<f64>,
    /// The drake workspace (examples/urdf, the examples crate); default: the one this tool was
    /// built from.
    #[arg(long, value_name = "DIR")]
    pub workspace: Option<PathBuf>,
}

fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size '{s}' is not WxH"))?;
    Ok((
        w.trim()
            .parse()
            .with_context(|| format!("--size '{s}': width"))?,
        h.trim()
            .parse()
            .with_context(|| format!("--size '{s}': height"))?,
    ))
}

fn parse_x0(s: &str) -> anyhow::Result<Vec<f64>> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .with_context(|| format!("--x0: '{v}' is not a number"))
        })
        .collect()
}

/// Runs `drake animate`.
pub fn run(args: &AnimateArgs) -> anyhow::Result<()> {
    let workspace = crate::workspace(args.workspace.as_deref())?;
    let size = parse_size(&args.size)?;
    let x0 = args.x0.as_deref().map(parse_x0).transpose()?;
    let plane = Plane::parse(&args.plane)
        .with_context(|| format!("--plane '{}' (use xz, yz or xy)", args.plane))?;
    let urdf = match (&args.urdf, &args.name) {
        (Some(p), None) => Some(p.clone()),
        (Some(_), Some(n)) => bail!("give an example name or --urdf, not both (got '{n}')"),
        (None, Some(n)) => {
            let p = workspace.join("examples/urdf").join(format!("{n}.urdf"));
            p.is_file().then_some(p)
        }
        (None, None) => bail!("name an example (e.g. Acrobot) or give --urdf PATH"),
    };
    let start = std::time::Instant::now();
    let stop_time = args.stop_time.unwrap_or(10.0);
    if urdf.is_none() && (args.trajectory.is_some() || args.component.is_some()) {
        bail!("--trajectory plays a URDF plant's recorded state (an examples/urdf name or --urdf)");
    }
    if let Some(urdf) = urdf {
        let stem = urdf
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("robot")
            .to_string();
        let out = args
            .output
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{stem}.gif")));
        let opts = AnimationOptions {
            fps: args.fps,
            size,
            rate: args.rate,
            ..Default::default()
        };
        let s = match &args.trajectory {
            Some(csv) => {
                if args.x0.is_some() || args.stop_time.is_some() {
                    bail!("--trajectory plays a recorded run: --x0 and --stop-time do not apply");
                }
                let plant = RigidBodyPlant::from_urdf_file(&urdf)
                    .with_context(|| format!("reading {}", urdf.display()))?;
                let table = CsvTable::read(csv)?;
                let tr = recorded_state(&plant, &table, args.component.as_deref(), csv)?;
                play_to_file(&Visualizer::rigid_body(&plant, plane), &tr, &out, &opts)
                    .with_context(|| format!("playing {} on {}", csv.display(), urdf.display()))?
            }
            None => animate_urdf(&urdf, plane, x0.as_deref(), stop_time, &out, &opts)
                .with_context(|| format!("animating {}", urdf.display()))?,
        };
        println!(
            "{}: {} frames, {} x {} px, {} to t = {} ({:.2} s)",
            s.path.display(),
            s.frames,
            s.width,
            s.height,
            if args.trajectory.is_some() {
                "played"
            } else {
                "simulated"
            },
            s.simulated_until,
            start.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    // A hand-written example: the examples crate's animate binary knows it.
    let name = args.name.as_deref().expect("checked above");
    let manifest = workspace.join("Cargo.toml");
    if !manifest.is_file() {
        bail!("{} not found: pass --workspace", manifest.display());
    }
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["run", "--release", "-q", "--manifest-path"])
        .arg(&manifest)
        .args(["-p", "drake-examples", "--bin", "animate", "--"])
        .arg(name)
        .args(["--stop-time", &stop_time.to_string()])
        .args(["--fps", &args.fps.to_string()])
        .args(["--size", &format!("{}x{}", size.0, size.1)])
        .args(["--plane", &args.plane]);
    if let Some(o) = &args.output {
        cmd.arg("-o").arg(o);
    }
    if let Some(x) = &args.x0 {
        cmd.args(["--x0", x]);
    }
    if let Some(r) = args.rate {
        cmd.args(["--rate", &r.to_string()]);
    }
    let status = cmd
        .status()
        .context("running the examples' animate tool with cargo")?;
    if !status.success() {
        bail!("animate {name} failed ({status})");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A recorded CSV's columns are found by the plant's state names: exactly, else by the one
    /// column ending in `.<name>`, or under `--component`; several candidates or none are
    /// errors naming the columns, and the trajectory interpolates the rows.
    #[test]
    fn recorded_state_reads_the_plants_columns() {
        let plant =
            RigidBodyPlant::from_urdf_str(include_str!("../../../examples/urdf/Acrobot.urdf"))
                .unwrap();
        let file = std::path::Path::new("run.csv");
        let one = CsvTable::parse(
            "time,A.shoulder,A.elbow,A.shoulder_dot,A.elbow_dot,C.elbow_torque\n0,1,2,3,4,5\n1,3,4,5,6,7\n",
            "run.csv",
        )
        .unwrap();
        let tr = recorded_state(&plant, &one, None, file).unwrap();
        assert_eq!(tr.eval(0.5), [2.0, 3.0, 4.0, 5.0]);
        let two = CsvTable::parse(
            "time,A.shoulder,A.elbow,A.shoulder_dot,A.elbow_dot,B.shoulder,B.elbow,B.shoulder_dot,B.elbow_dot\n0,1,2,3,4,9,9,9,9\n1,1,2,3,4,9,9,9,9\n",
            "run.csv",
        )
        .unwrap();
        let e = recorded_state(&plant, &two, None, file)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("several columns end in '.shoulder' (A.shoulder, B.shoulder)"),
            "{e}"
        );
        let tr = recorded_state(&plant, &two, Some("B"), file).unwrap();
        assert_eq!(tr.eval(0.0), [9.0; 4]);
        let e = recorded_state(&plant, &two, Some("C"), file)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no column for the state 'shoulder' of Acrobot in component C"),
            "{e}"
        );
    }

    #[test]
    fn animate_cli_writes_a_urdf_movie() {
        let dir = std::env::temp_dir().join(format!("drake_cli_animate_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("acrobot.gif");
        let args = AnimateArgs {
            name: Some("Acrobot".into()),
            urdf: None,
            stop_time: Some(1.0),
            trajectory: None,
            component: None,
            output: Some(out.clone()),
            fps: 10.0,
            size: "80x60".into(),
            x0: Some("1,-0.5,0,0".into()),
            plane: "xz".into(),
            rate: None,
            workspace: None,
        };
        run(&args).unwrap();
        let info = drake_core::visualization::decode_gif_info(&out).unwrap();
        assert_eq!((info.width, info.height, info.frames), (80, 60, 11));
        assert!(parse_size("12x").is_err());
        assert_eq!(parse_x0("1, -2").unwrap(), [1.0, -2.0]);
        let bad = AnimateArgs {
            plane: "zz".into(),
            ..args
        };
        assert!(run(&bad).is_err());
    }
}
