//! [`animate_to_file`]: simulate a plant and write the movie of its visualizer.

use super::gif_writer::GifWriter;
use super::playback::{playback, FrameSink, PlaybackOptions};
use super::rigid_body::demo_state;
use super::scene::{Plane, View};
use super::svg::SvgAnimationWriter;
use super::{Draw, Visualizer};
use crate::analysis::{simulate, Recording, SimulationOptions};
use crate::error::{Error, Result};
use crate::framework::System;
use crate::multibody::RigidBodyPlant;
use std::path::{Path, PathBuf};

/// Options of [`animate_to_file`].
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationOptions {
    /// Frames per second (> 0). Default 30.
    pub fps: f64,
    /// Image size (width, height) in pixels. Default 640 x 480.
    pub size: (u32, u32),
    /// Pacing of the playback (see [`PlaybackOptions::rate`]); default `None`, as fast as
    /// possible (a file need not be written in real time).
    pub rate: Option<f64>,
    /// A fixed world rectangle, or `None` (the default) to fit the motion.
    pub view: Option<View>,
    /// Caption frames with the time. Default true.
    pub show_time: bool,
    /// The simulation's options (its recording is raised to at least
    /// [`Recording::Steps`]; the default records densely).
    pub simulation: SimulationOptions,
}

impl Default for AnimationOptions {
    fn default() -> Self {
        AnimationOptions {
            fps: 30.0,
            size: (640, 480),
            rate: None,
            view: None,
            show_time: true,
            simulation: SimulationOptions::default(),
        }
    }
}

/// What [`animate_to_file`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationSummary {
    /// The file written.
    pub path: PathBuf,
    /// Frames written: `floor(stop_time * fps) + 1` (see
    /// [`frame_times`](super::frame_times)).
    pub frames: usize,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The time the simulation reached (less than the stop time when an event handler
    /// stopped it; the remaining frames hold the final state).
    pub simulated_until: f64,
    /// The world rectangle shown.
    pub view: View,
}

/// Simulates `plant` from `x0` (its initial state when `None`) over `[0, stop_time]` with zero
/// inputs and `opts.simulation`, then plays its output trajectory through `visualizer`
/// (whose input frame must match the plant's output frame) into a movie at `path`: an
/// animated GIF for `.gif`, an animated SVG for `.svg` (the extension decides,
/// case-insensitively; others are an error). Frames cover `[0, stop_time]` at `opts.fps`.
///
/// Errors: a bad stop time or extension, a simulation failure (the error names the system and
/// time), a frame mismatch, or a write failure naming the file.
pub fn animate_to_file<S: System + ?Sized, V: Draw + ?Sized>(
    plant: &S,
    visualizer: &V,
    x0: Option<&[f64]>,
    stop_time: f64,
    path: impl AsRef<Path>,
    opts: &AnimationOptions,
) -> Result<AnimationSummary> {
    let path = path.as_ref();
    if !(stop_time.is_finite() && stop_time >= 0.0) {
        return Err(Error::invalid(
            plant.name(),
            format!("stop time {stop_time}: need a finite time >= 0"),
        ));
    }
    let mut sink = movie_sink(path)?;
    let mut sim_opts = opts.simulation.clone();
    if sim_opts.recording == Recording::Off {
        sim_opts.recording = Recording::Steps;
    }
    let sim = simulate(plant, (0.0, stop_time), x0, &sim_opts).map_err(|e| e.error)?;
    let popts = PlaybackOptions {
        fps: opts.fps,
        rate: opts.rate,
        size: opts.size,
        span: Some((0.0, stop_time)),
        view: opts.view,
        show_time: opts.show_time,
    };
    let summary = playback(visualizer, &sim.output, &popts, sink.as_mut())?;
    sink_summary(path, summary, sim.final_time)
}

/// The movie writer for `path`: an animated GIF for `.gif`, an animated SVG for `.svg` (the
/// extension decides, case-insensitively; others are an error naming the file).
fn movie_sink(path: &Path) -> Result<Box<dyn FrameSink>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    Ok(match ext.as_str() {
        "gif" => Box::new(GifWriter::create(path)?),
        "svg" => Box::new(SvgAnimationWriter::new(path)),
        other => {
            return Err(Error::Io {
                path: path.display().to_string(),
                message: format!("unknown movie format '.{other}' (use .gif or .svg)"),
            })
        }
    })
}

fn sink_summary(
    path: &Path,
    summary: super::playback::PlaybackSummary,
    until: f64,
) -> Result<AnimationSummary> {
    Ok(AnimationSummary {
        path: path.to_path_buf(),
        frames: summary.frames,
        width: summary.size.0,
        height: summary.size.1,
        simulated_until: until,
        view: summary.view,
    })
}

/// Plays a recorded `trajectory` (in `visualizer`'s input frame, e.g. a plant's state read
/// from a simulation's CSV) over its span into a movie at `path` (`.gif` or `.svg`, as
/// [`animate_to_file`]); `opts.simulation` is unused. The summary's `simulated_until` is the
/// trajectory's end.
///
/// Errors: an empty trajectory or one in another frame, a bad extension, a write failure
/// naming the file.
pub fn play_to_file<V: Draw + ?Sized>(
    visualizer: &V,
    trajectory: &crate::trajectory::Trajectory,
    path: impl AsRef<Path>,
    opts: &AnimationOptions,
) -> Result<AnimationSummary> {
    let path = path.as_ref();
    let mut sink = movie_sink(path)?;
    let popts = PlaybackOptions {
        fps: opts.fps,
        rate: opts.rate,
        size: opts.size,
        span: None,
        view: opts.view,
        show_time: opts.show_time,
    };
    let summary = playback(visualizer, trajectory, &popts, sink.as_mut())?;
    let until = trajectory.span().map_or(0.0, |s| s.1);
    sink_summary(path, summary, until)
}

/// Animates the URDF model at `urdf` (see [`RigidBodyPlant::from_urdf_file`]) passively
/// (zero inputs) from `x0`, or from [`demo_state`] when `None`, projected onto `plane`, into
/// `path` (see [`animate_to_file`]). Models with loop closures are simulated with constraint
/// projection on.
pub fn animate_urdf(
    urdf: impl AsRef<Path>,
    plane: Plane,
    x0: Option<&[f64]>,
    stop_time: f64,
    path: impl AsRef<Path>,
    opts: &AnimationOptions,
) -> Result<AnimationSummary> {
    let plant = RigidBodyPlant::from_urdf_file(urdf)?;
    let viz = Visualizer::rigid_body(&plant, plane);
    let x0 = match x0 {
        Some(x) => x.to_vec(),
        None => demo_state(&plant),
    };
    let mut opts = opts.clone();
    if plant.num_constraints() > 0 {
        opts.simulation.project_constraints = true;
    }
    animate_to_file(&plant, &viz, Some(&x0), stop_time, path, &opts)
}
