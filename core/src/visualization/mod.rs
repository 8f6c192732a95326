//! Visualization (the Drake manual's section 3.3): visualizers, playback and movie files.
//!
//! A *visualizer* draws one frame for one value of a plant's output. Here that is a [`Draw`]
//! implementation (its [`source_frame`](Draw::source_frame) is the plant's output frame and its
//! [`draw`](Draw::draw) fills a [`Scene`] of 2-D primitives in world coordinates), wrapped in a
//! [`Visualizer`], which is also a [`System`] with that input, no state and no outputs, so
//! that it cascades after the plant like Drake's visualizers (`cascade(plant, visualizer)`
//! checks that the frames match). Provided drawings:
//!
//! - [`RigidBodyDrawing`]: a URDF [`RigidBodyPlant`]'s links
//!   (visual shapes, lines between joint origins, centre-of-mass dots) projected onto a
//!   [`Plane`] (x-z by default in the examples);
//! - [`BouncingBallDrawing`]: the manual's bouncing ball over its ground line;
//! - [`FnDrawing`]: any closure.
//!
//! [`playback`] replays a recorded output trajectory through a visualizer: frames at a fixed
//! frame rate, paced at a multiple of real time or as fast as possible, into a [`FrameSink`]
//! (a closure, a [`GifWriter`], an [`SvgAnimationWriter`]). [`animate_to_file`] simulates a
//! plant and writes the movie (an animated GIF or SVG, chosen by the file extension);
//! [`animate_urdf`] does it for a URDF file.
//!
//! ```
//! use drake_core::multibody::RigidBodyPlant;
//! use drake_core::visualization::{animate_to_file, decode_gif_info, demo_state, AnimationOptions, Plane, Visualizer};
//!
//! let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/urdf/Pendulum.urdf");
//! let plant = RigidBodyPlant::from_urdf_file(urdf).unwrap();
//! let viz = Visualizer::rigid_body(&plant, Plane::XZ);
//! let path = std::env::temp_dir().join("drake_doc_pendulum.gif");
//! let opts = AnimationOptions { fps: 10.0, size: (160, 120), ..Default::default() };
//! let x0 = demo_state(&plant);
//! let summary = animate_to_file(&plant, &viz, Some(&x0), 1.0, &path, &opts).unwrap();
//! assert_eq!(summary.frames, 11); // t = 0, 0.1, ..., 1.0
//! let info = decode_gif_info(&path).unwrap();
//! assert_eq!((info.width, info.height, info.frames), (160, 120, 11));
//! ```

mod animate;
mod ball;
mod gif_writer;
mod playback;
mod render;
mod rigid_body;
mod scene;
mod svg;

pub use animate::{
    animate_to_file, animate_urdf, play_to_file, AnimationOptions, AnimationSummary,
};
pub use ball::BouncingBallDrawing;
pub use gif_writer::{decode_gif, decode_gif_info, GifInfo, GifWriter};
pub use playback::{frame_times, playback, FrameData, FrameSink, PlaybackOptions, PlaybackSummary};
pub use render::{render, render_into, render_svg, Image};
pub use rigid_body::{demo_state, RigidBodyDrawing};
pub use scene::{Color, PixelTransform, Plane, Point, Primitive, Scene, View};
pub use svg::SvgAnimationWriter;

use crate::error::{Error, Result};
use crate::framework::{Frame, System};
use crate::multibody::RigidBodyPlant;

/// What a visualizer draws: one [`Scene`] for one input value.
pub trait Draw {
    /// Name (errors, the visualizer system's name).
    fn label(&self) -> &str;
    /// The frame of the values drawn: the output frame of the plant being drawn (the
    /// visualizer system's input frame).
    fn source_frame(&self) -> Frame;
    /// Draws the frame for input `u` (`source_frame().dim()` elements) at time `t` into `scene`
    /// (empty on entry, white background). Primitives are in world coordinates (metres).
    fn draw(&self, t: f64, u: &[f64], scene: &mut Scene) -> Result<()>;
    /// A fixed world rectangle to show, or `None` (the default) to fit every frame of a
    /// playback (see [`PlaybackOptions::view`]).
    fn view(&self) -> Option<View> {
        None
    }
}

impl<D: Draw + ?Sized> Draw for &D {
    fn label(&self) -> &str {
        (**self).label()
    }
    fn source_frame(&self) -> Frame {
        (**self).source_frame()
    }
    fn draw(&self, t: f64, u: &[f64], scene: &mut Scene) -> Result<()> {
        (**self).draw(t, u, scene)
    }
    fn view(&self) -> Option<View> {
        (**self).view()
    }
}

impl<D: Draw + ?Sized> Draw for Box<D> {
    fn label(&self) -> &str {
        (**self).label()
    }
    fn source_frame(&self) -> Frame {
        (**self).source_frame()
    }
    fn draw(&self, t: f64, u: &[f64], scene: &mut Scene) -> Result<()> {
        (**self).draw(t, u, scene)
    }
    fn view(&self) -> Option<View> {
        (**self).view()
    }
}

/// A visualizer: a [`Draw`] as a [`System`] with input frame [`Draw::source_frame`], no state,
/// no outputs, no feedthrough, time invariant. As a system it computes nothing (its
/// `dynamics` and `output` write nothing); it exists so that diagrams check the frame
/// connection. Drawing happens through [`Draw`] (which it forwards), e.g. in [`playback`]
/// of the plant's output trajectory.
#[derive(Clone, Debug)]
pub struct Visualizer<D> {
    drawing: D,
    name: String,
    input: Frame,
}

impl<D: Draw> Visualizer<D> {
    /// The visualizer of `drawing`.
    pub fn new(drawing: D) -> Self {
        let name = drawing.label().to_string();
        let input = drawing.source_frame();
        Visualizer {
            drawing,
            name,
            input,
        }
    }

    /// The drawing.
    pub fn drawing(&self) -> &D {
        &self.drawing
    }

    /// Draws the frame for `u` at `t` into a new scene.
    pub fn scene(&self, t: f64, u: &[f64]) -> Result<Scene> {
        let mut s = Scene::new();
        self.draw(t, u, &mut s)?;
        Ok(s)
    }
}

impl Visualizer<RigidBodyDrawing> {
    /// The visualizer of a URDF plant projected onto `plane` (see [`RigidBodyDrawing`]).
    pub fn rigid_body(plant: &RigidBodyPlant, plane: Plane) -> Self {
        Visualizer::new(RigidBodyDrawing::new(plant, plane))
    }
}

impl Visualizer<BouncingBallDrawing> {
    /// The visualizer of a bouncing ball of radius `radius` whose output frame is `input`
    /// (height coordinate `q`; see [`BouncingBallDrawing::new`]).
    pub fn bouncing_ball(input: Frame, radius: f64) -> Result<Self> {
        Ok(Visualizer::new(BouncingBallDrawing::new(input, radius)?))
    }
}

impl<F> Visualizer<FnDrawing<F>>
where
    F: Fn(f64, &[f64], &mut Scene) -> Result<()>,
{
    /// A visualizer from a closure `f(t, u, scene)` with input frame `input`.
    pub fn from_fn(name: impl Into<String>, input: Frame, f: F) -> Self {
        Visualizer::new(FnDrawing {
            name: name.into(),
            input,
            f,
            view: None,
        })
    }
}

impl<D: Draw> Draw for Visualizer<D> {
    fn label(&self) -> &str {
        &self.name
    }
    fn source_frame(&self) -> Frame {
        self.input.clone()
    }
    fn draw(&self, t: f64, u: &[f64], scene: &mut Scene) -> Result<()> {
        if u.len() != self.input.dim() {
            return Err(Error::WrongSize {
                system: self.name.clone(),
                what: "input".into(),
                expected: self.input.dim(),
                got: u.len(),
            });
        }
        self.drawing.draw(t, u, scene)
    }
    fn view(&self) -> Option<View> {
        self.drawing.view()
    }
}

impl<D: Draw> System for Visualizer<D> {
    fn name(&self) -> &str {
        &self.name
    }
    fn num_continuous_states(&self) -> usize {
        0
    }
    fn num_inputs(&self) -> usize {
        self.input.dim()
    }
    fn num_outputs(&self) -> usize {
        0
    }
    fn direct_feedthrough(&self) -> bool {
        false
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        false
    }
    fn time_invariant(&self) -> bool {
        true
    }
    fn is_smooth(&self) -> bool {
        true
    }
    fn input_frame(&self) -> Frame {
        self.input.clone()
    }
    fn output_frame(&self) -> Frame {
        Frame::empty()
    }
    fn dynamics(&self, _t: f64, _x: &[f64], _u: &[f64], _xcdot: &mut [f64]) -> Result<()> {
        Ok(())
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) -> Result<()> {
        Ok(())
    }
}

/// A [`Draw`] from a closure `f(t, u, scene)` (see [`Visualizer::from_fn`]).
#[derive(Clone)]
pub struct FnDrawing<F> {
    name: String,
    input: Frame,
    f: F,
    view: Option<View>,
}

impl<F> FnDrawing<F>
where
    F: Fn(f64, &[f64], &mut Scene) -> Result<()>,
{
    /// A drawing named `name` with input frame `input`, drawn by `f(t, u, scene)`.
    pub fn new(name: impl Into<String>, input: Frame, f: F) -> Self {
        FnDrawing {
            name: name.into(),
            input,
            f,
            view: None,
        }
    }

    /// The same drawing with a fixed view (see [`Draw::view`]).
    pub fn with_view(mut self, view: View) -> Self {
        self.view = Some(view);
        self
    }
}

impl<F> std::fmt::Debug for FnDrawing<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FnDrawing({}, {})", self.name, self.input)
    }
}

impl<F> Draw for FnDrawing<F>
where
    F: Fn(f64, &[f64], &mut Scene) -> Result<()>,
{
    fn label(&self) -> &str {
        &self.name
    }
    fn source_frame(&self) -> Frame {
        self.input.clone()
    }
    fn draw(&self, t: f64, u: &[f64], scene: &mut Scene) -> Result<()> {
        (self.f)(t, u, scene)
    }
    fn view(&self) -> Option<View> {
        self.view
    }
}

#[cfg(test)]
mod tests;
