//! Movies of the examples: simulate one passively and write an animated GIF or SVG.
//!
//! ```text
//! animate Acrobot --stop-time 10 -o acrobot.gif        # a URDF plant of examples/urdf
//! animate BouncingBall --stop-time 5 -o ball.gif --fps 25 --size 320x480
//! animate --urdf my_robot.urdf --plane yz -o robot.svg
//! animate --list
//! ```
//!
//! Options: `--stop-time T` (default 10), `-o/--output PATH` (default `<name>.gif`; `.gif` or
//! `.svg`), `--fps F` (default 30), `--size WxH` (default 640x480), `--x0 a,b,...` (initial
//! state; default the example's), `--plane xz|yz|xy` (URDF plants, default xz), `--rate R`
//! (pace the writing at R times real time; default as fast as possible), `--tolerance TOL`.
//!
//! Names: `BouncingBall` (the manual's ball), `PendulumPlant` (Drake's hand-written pendulum,
//! `drake_examples::pendulum::Pendulum`), and every URDF in `examples/urdf/` by file stem
//! (`Acrobot`, `CartPole`, `FourBar`, `Iiwa7`, `Pendulum`, `ThreeLinkArm`), which start from
//! `drake_core::visualization::demo_state` (0.5 rad on every revolute joint) unless `--x0` is given.

#![forbid(unsafe_code)]

use drake_core::visualization::{
    animate_to_file, animate_urdf, AnimationOptions, AnimationSummary, Color, Plane, Visualizer,
};
use drake_core::{SimulationOptions, System};
use drake_examples::pendulum::Pendulum;
use drake_examples::BouncingBall;
use std::path::{Path, PathBuf};

const USAGE: &str = "usage: animate NAME|--urdf PATH [--stop-time T] [-o PATH] [--fps F] \
[--size WxH] [--x0 a,b,...] [--plane xz|yz|xy] [--rate R] [--tolerance TOL] | --list";

/// The URDF folder of this workspace.
fn urdf_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf")
}

/// The example names: the hand-written ones, then the URDF stems.
fn names() -> Vec<String> {
    let mut v = vec!["BouncingBall".to_string(), "PendulumPlant".to_string()];
    let mut urdfs: Vec<String> = std::fs::read_dir(urdf_dir())
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let p = e.path();
                    (p.extension()? == "urdf").then(|| p.file_stem()?.to_str().map(String::from))?
                })
                .collect()
        })
        .unwrap_or_default();
    urdfs.sort();
    v.extend(urdfs);
    v
}

#[derive(Debug)]
struct Args {
    name: Option<String>,
    urdf: Option<PathBuf>,
    stop_time: f64,
    output: Option<PathBuf>,
    fps: f64,
    size: (u32, u32),
    x0: Option<Vec<f64>>,
    plane: Plane,
    rate: Option<f64>,
    tolerance: Option<f64>,
    list: bool,
}

fn parse(argv: &[String]) -> Result<Args, String> {
    let mut a = Args {
        name: None,
        urdf: None,
        stop_time: 10.0,
        output: None,
        fps: 30.0,
        size: (640, 480),
        x0: None,
        plane: Plane::XZ,
        rate: None,
        tolerance: None,
        list: false,
    };
    let num = |flag: &str, v: Option<&String>| -> Result<f64, String> {
        let v = v.ok_or(format!("{flag} needs a value"))?;
        v.parse::<f64>()
            .map_err(|_| format!("{flag}: '{v}' is not a number"))
    };
    let mut it = argv.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--stop-time" => a.stop_time = num(arg, it.next())?,
            "-o" | "--output" => {
                a.output = Some(PathBuf::from(it.next().ok_or("-o needs a path")?));
            }
            "--fps" => a.fps = num(arg, it.next())?,
            "--rate" => a.rate = Some(num(arg, it.next())?),
            "--tolerance" => a.tolerance = Some(num(arg, it.next())?),
            "--size" => {
                let v = it.next().ok_or("--size needs WxH")?;
                let (w, h) = v
                    .split_once(['x', 'X'])
                    .ok_or(format!("--size: '{v}' is not WxH"))?;
                let p = |s: &str| {
                    s.parse::<u32>()
                        .map_err(|_| format!("--size: '{v}' is not WxH"))
                };
                a.size = (p(w)?, p(h)?);
            }
            "--x0" => {
                let v = it.next().ok_or("--x0 needs a,b,...")?;
                let x: Result<Vec<f64>, _> =
                    v.split(',').map(|s| s.trim().parse::<f64>()).collect();
                a.x0 = Some(x.map_err(|_| format!("--x0: '{v}' is not a comma-separated list"))?);
            }
            "--plane" => {
                let v = it.next().ok_or("--plane needs xz, yz or xy")?;
                a.plane = Plane::parse(v).ok_or(format!("--plane: '{v}' (use xz, yz or xy)"))?;
            }
            "--urdf" => a.urdf = Some(PathBuf::from(it.next().ok_or("--urdf needs a path")?)),
            "--list" => a.list = true,
            "-h" | "--help" => return Err(USAGE.into()),
            s if s.starts_with('-') => return Err(format!("unknown option '{s}'\n{USAGE}")),
            s => {
                if a.name.is_some() {
                    return Err(format!("more than one example name ('{s}')\n{USAGE}"));
                }
                a.name = Some(s.to_string());
            }
        }
    }
    Ok(a)
}

fn run(a: &Args) -> Result<AnimationSummary, String> {
    let mut opts = AnimationOptions {
        fps: a.fps,
        size: a.size,
        rate: a.rate,
        ..Default::default()
    };
    if let Some(tol) = a.tolerance {
        opts.simulation = SimulationOptions::with_tolerance(tol);
    }
    let err = |e: drake_core::Error| e.to_string();
    let default_out = |name: &str| PathBuf::from(format!("{name}.gif"));
    if let Some(urdf) = &a.urdf {
        let stem = urdf
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("robot")
            .to_string();
        let out = a.output.clone().unwrap_or_else(|| default_out(&stem));
        return animate_urdf(urdf, a.plane, a.x0.as_deref(), a.stop_time, out, &opts).map_err(err);
    }
    let name = a.name.as_deref().ok_or(USAGE)?;
    let out = a.output.clone().unwrap_or_else(|| default_out(name));
    match name {
        "BouncingBall" => {
            let ball = BouncingBall::new();
            let viz = Visualizer::bouncing_ball(ball.output_frame(), ball.r()).map_err(err)?;
            let x0 = a.x0.clone();
            animate_to_file(&ball, &viz, x0.as_deref(), a.stop_time, out, &opts).map_err(err)
        }
        "PendulumPlant" => {
            let p = Pendulum::default();
            let l = p.l;
            let viz = Visualizer::from_fn(
                "PendulumPlantVisualizer",
                p.output_frame(),
                move |_t, u, s| {
                    let tip = [l * u[0].sin(), -l * u[0].cos()];
                    s.line([-0.3 * l, 0.0], [0.3 * l, 0.0], Color::BLACK, 3.0);
                    s.line([0.0, 0.0], tip, Color::DARK_GRAY, 3.0);
                    s.circle(tip, 0.1 * l, Some(Color::BLUE), Some(Color::BLACK));
                    s.dot([0.0, 0.0], 3.0, Color::BLACK, None);
                    Ok(())
                },
            );
            let x0 = a.x0.clone();
            animate_to_file(&p, &viz, x0.as_deref(), a.stop_time, out, &opts).map_err(err)
        }
        other => {
            let urdf = urdf_dir().join(format!("{other}.urdf"));
            if !urdf.is_file() {
                return Err(format!(
                    "unknown example '{other}' (known: {})",
                    names().join(", ")
                ));
            }
            animate_urdf(&urdf, a.plane, a.x0.as_deref(), a.stop_time, out, &opts).map_err(err)
        }
    }
}

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let args = match parse(&argv) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if args.list {
        for n in names() {
            println!("{n}");
        }
        return;
    }
    let start = std::time::Instant::now();
    match run(&args) {
        Ok(s) => println!(
            "{}: {} frames, {} x {} px, simulated to t = {} ({:.2} s)",
            s.path.display(),
            s.frames,
            s.width,
            s.height,
            s.simulated_until,
            start.elapsed().as_secs_f64()
        ),
        Err(e) => {
            eprintln!("animate: {e}");
            std::process::exit(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drake_core::visualization::decode_gif_info;

    fn args(s: &str) -> Args {
        parse(&s.split_whitespace().map(String::from).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn animate_parses_arguments() {
        let a = args("Acrobot --stop-time 2.5 -o a.gif --fps 12 --size 320x240 --x0 1,0.5,0,0 --plane yz --rate 2");
        assert_eq!(a.name.as_deref(), Some("Acrobot"));
        assert_eq!(a.stop_time, 2.5);
        assert_eq!(a.fps, 12.0);
        assert_eq!(a.size, (320, 240));
        assert_eq!(a.x0, Some(vec![1.0, 0.5, 0.0, 0.0]));
        assert_eq!(a.plane, Plane::YZ);
        assert_eq!(a.rate, Some(2.0));
        assert!(parse(&["--size".into(), "big".into()]).is_err());
        assert!(parse(&["--bogus".into()]).is_err());
        let n = names();
        for want in [
            "BouncingBall",
            "PendulumPlant",
            "Acrobot",
            "CartPole",
            "Pendulum",
        ] {
            assert!(n.iter().any(|x| x == want), "{want} missing from {n:?}");
        }
    }

    #[test]
    fn animate_bouncing_ball_and_acrobot_movies() {
        let dir = std::env::temp_dir().join(format!("drake_animate_bin_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, stop, fps) in [
            ("BouncingBall", 2.0, 10.0),
            ("Acrobot", 1.0, 10.0),
            ("PendulumPlant", 1.0, 5.0),
        ] {
            let out = dir.join(format!("{name}.gif"));
            let mut a = args(&format!("{name} --size 120x90"));
            a.stop_time = stop;
            a.fps = fps;
            a.output = Some(out.clone());
            let s = run(&a).unwrap();
            let want = (stop * fps) as usize + 1;
            assert_eq!(s.frames, want, "{name}");
            let info = decode_gif_info(&out).unwrap();
            assert_eq!(
                (info.width, info.height, info.frames),
                (120, 90, want),
                "{name}"
            );
        }
        let mut a = args("Nope");
        a.output = Some(dir.join("nope.gif"));
        assert!(run(&a).unwrap_err().contains("unknown example"));
    }
}
