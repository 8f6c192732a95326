//! A trajectory as a system: an input tape that can be cascaded into another system.

use crate::error::Result;
use crate::framework::{EventOutcome, Frame, System};
use crate::trajectory::Trajectory;

/// Plays a [`Trajectory`] back as its output (no inputs). Jumps of the trajectory are events:
/// the source's one discrete state is the index of the current segment, and a zero crossing at
/// each break advances it, so the simulator stops exactly at the jump instead of integrating
/// across it. Outside its span the trajectory is held at its end values.
#[derive(Clone, Debug)]
pub struct TrajectorySource {
    name: String,
    traj: Trajectory,
    breaks: Vec<f64>,
}

impl TrajectorySource {
    /// A source playing `traj`, called `name`.
    pub fn new(name: impl Into<String>, traj: Trajectory) -> Self {
        let breaks = traj.break_times();
        TrajectorySource {
            name: name.into(),
            traj,
            breaks,
        }
    }

    /// The trajectory played.
    pub fn trajectory(&self) -> &Trajectory {
        &self.traj
    }

    fn segment(&self, x: &[f64]) -> usize {
        x[0].max(0.0) as usize
    }
}

impl System for TrajectorySource {
    fn name(&self) -> &str {
        &self.name
    }
    fn num_continuous_states(&self) -> usize {
        0
    }
    fn num_discrete_states(&self) -> usize {
        1
    }
    fn num_inputs(&self) -> usize {
        0
    }
    fn num_outputs(&self) -> usize {
        self.traj.dim()
    }
    fn direct_feedthrough(&self) -> bool {
        false
    }
    fn kind(&self) -> crate::framework::SystemKind {
        crate::framework::SystemKind::GENERAL
    }
    fn output_frame(&self) -> Frame {
        self.traj.frame().clone()
    }
    fn integer_states(&self) -> Vec<usize> {
        vec![0]
    }
    fn state_frame(&self) -> Frame {
        Frame::new(format!("{}_x", self.name), ["segment"])
    }
    fn initial_state(&self, t0: f64, _u: &[f64], x: &mut [f64]) {
        // The segment holding t0 (right-continuous: a break at t0 is already passed).
        x[0] = self.breaks.partition_point(|&b| b <= t0) as f64;
    }
    fn dynamics(&self, _t: f64, _x: &[f64], _u: &[f64], _xdot: &mut [f64]) -> Result<()> {
        Ok(())
    }
    fn output(&self, t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
        self.traj.eval_in_segment(self.segment(x), t, y);
        Ok(())
    }
    fn num_zero_crossings(&self) -> usize {
        usize::from(!self.breaks.is_empty())
    }
    fn zero_crossings(&self, t: f64, x: &[f64], _u: &[f64], z: &mut [f64]) -> Result<()> {
        if let Some(zz) = z.first_mut() {
            *zz = match self.breaks.get(self.segment(x)) {
                Some(&b) => b - t,
                None => 1.0,
            };
        }
        Ok(())
    }
    fn handle_event(
        &self,
        _t: f64,
        x: &mut [f64],
        _u: &[f64],
        _triggered: &[usize],
    ) -> Result<EventOutcome> {
        x[0] += 1.0;
        Ok(EventOutcome::CONTINUE)
    }
}
