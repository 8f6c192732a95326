//! A system behind a `RefCell`, so that an instance can change parameters of the system that
//! its Co-Simulation simulator borrows (between steps, never during one).

use std::cell::RefCell;

use drake_core::{EventOutcome, Frame, InputLimits, Parameter, Result, SampleTime, System};

/// A system whose parameters can be set through a shared reference.
pub struct Shared<S> {
    name: String,
    cell: RefCell<S>,
}

impl<S: System> Shared<S> {
    /// Wraps `sys`.
    pub fn new(sys: S) -> Self {
        Shared {
            name: sys.name().to_string(),
            cell: RefCell::new(sys),
        }
    }

    /// Sets parameter `index`. Must not be called while the system is being evaluated.
    pub fn set_parameter_shared(&self, index: usize, value: f64) -> Result<()> {
        self.cell.borrow_mut().set_parameter(index, value)
    }
}

#[rustfmt::skip]
impl<S: System> System for Shared<S> {
    fn name(&self) -> &str { &self.name }
    fn num_continuous_states(&self) -> usize { self.cell.borrow().num_continuous_states() }
    fn num_discrete_states(&self) -> usize { self.cell.borrow().num_discrete_states() }
    fn num_inputs(&self) -> usize { self.cell.borrow().num_inputs() }
    fn num_outputs(&self) -> usize { self.cell.borrow().num_outputs() }
    fn direct_feedthrough(&self) -> bool { self.cell.borrow().direct_feedthrough() }
    fn feedthrough(&self, o: usize, i: usize) -> bool { self.cell.borrow().feedthrough(o, i) }
    fn time_invariant(&self) -> bool { self.cell.borrow().time_invariant() }
    fn is_smooth(&self) -> bool { self.cell.borrow().is_smooth() }
    fn sample_times(&self) -> Vec<SampleTime> { self.cell.borrow().sample_times() }
    fn input_frame(&self) -> Frame { self.cell.borrow().input_frame() }
    fn state_frame(&self) -> Frame { self.cell.borrow().state_frame() }
    fn output_frame(&self) -> Frame { self.cell.borrow().output_frame() }
    fn initial_state(&self, t0: f64, u: &[f64], x: &mut [f64]) { self.cell.borrow().initial_state(t0, u, x) }
    #[inline]
    fn dynamics(&self, t: f64, x: &[f64], u: &[f64], xcdot: &mut [f64]) -> Result<()> { self.cell.borrow().dynamics(t, x, u, xcdot) }
    fn update(&self, t: f64, hits: &[usize], x: &[f64], u: &[f64], xd: &mut [f64]) -> Result<()> { self.cell.borrow().update(t, hits, x, u, xd) }
    #[inline]
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) -> Result<()> { self.cell.borrow().output(t, x, u, y) }
    fn num_zero_crossings(&self) -> usize { self.cell.borrow().num_zero_crossings() }
    #[inline]
    fn zero_crossings(&self, t: f64, x: &[f64], u: &[f64], z: &mut [f64]) -> Result<()> { self.cell.borrow().zero_crossings(t, x, u, z) }
    fn handle_event(&self, t: f64, x: &mut [f64], u: &[f64], tr: &[usize]) -> Result<EventOutcome> { self.cell.borrow().handle_event(t, x, u, tr) }
    fn num_constraints(&self) -> usize { self.cell.borrow().num_constraints() }
    fn constraints(&self, x: &[f64], phi: &mut [f64]) -> Result<()> { self.cell.borrow().constraints(x, phi) }
    fn dynamics_jacobian(&self, t: f64, x: &[f64], u: &[f64], a: &mut [f64], b: &mut [f64]) -> Result<bool> { self.cell.borrow().dynamics_jacobian(t, x, u, a, b) }
    fn output_jacobian(&self, t: f64, x: &[f64], u: &[f64], c: &mut [f64], d: &mut [f64]) -> Result<bool> { self.cell.borrow().output_jacobian(t, x, u, c, d) }
    fn input_limits(&self) -> Option<InputLimits> { self.cell.borrow().input_limits() }
    fn parameters(&self) -> Vec<Parameter> { self.cell.borrow().parameters() }
    fn set_parameter(&mut self, index: usize, value: f64) -> Result<()> { self.cell.get_mut().set_parameter(index, value) }
    fn num_states(&self) -> usize { self.cell.borrow().num_states() }
}
