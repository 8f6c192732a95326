//! A first-order lag `tau xdot = k u - x`, `y = x`, exported as an FMU by the one
//! `export_fmu!` line at the bottom.

use drake_core::{Error, Frame, Parameter, Result, System};

/// A first-order lag with time constant `tau` (fixed) and gain `k` (tunable).
#[derive(Clone, Debug)]
pub struct FirstOrderLag {
    /// Time constant (s), > 0.
    pub tau: f64,
    /// Gain.
    pub k: f64,
}

impl Default for FirstOrderLag {
    fn default() -> Self {
        FirstOrderLag { tau: 1.0, k: 1.0 }
    }
}

impl System for FirstOrderLag {
    fn name(&self) -> &str {
        "FirstOrderLag"
    }
    fn num_continuous_states(&self) -> usize {
        1
    }
    fn num_inputs(&self) -> usize {
        1
    }
    fn num_outputs(&self) -> usize {
        1
    }
    fn direct_feedthrough(&self) -> bool {
        false
    }
    fn time_invariant(&self) -> bool {
        true
    }
    fn input_frame(&self) -> Frame {
        Frame::new("FirstOrderLag_u", ["u"])
    }
    fn state_frame(&self) -> Frame {
        Frame::new("FirstOrderLag_x", ["x"])
    }
    fn output_frame(&self) -> Frame {
        Frame::new("FirstOrderLag_y", ["y"])
    }
    fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xdot: &mut [f64]) -> Result<()> {
        xdot[0] = (self.k * u[0] - x[0]) / self.tau;
        Ok(())
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
        y[0] = x[0];
        Ok(())
    }
    fn parameters(&self) -> Vec<Parameter> {
        vec![
            Parameter::fixed("tau", self.tau, "time constant (s)"),
            Parameter {
                tunable: true,
                ..Parameter::fixed("k", self.k, "gain")
            },
        ]
    }
    fn set_parameter(&mut self, index: usize, value: f64) -> Result<()> {
        match index {
            0 if value > 0.0 && value.is_finite() => self.tau = value,
            0 => {
                return Err(Error::invalid(
                    self.name(),
                    format!("tau = {value} must be > 0"),
                ))
            }
            1 => self.k = value,
            _ => return Err(Error::invalid(self.name(), format!("no parameter {index}"))),
        }
        Ok(())
    }
}

drake_fmu_export::export_fmu!(FirstOrderLag, FirstOrderLag::default());
