//! Getting and setting variables by value reference (Real, Integer, Boolean).
//!
//! Value references are checked by index (no allocation); every value of a set call is checked
//! before any is applied.

use drake_core::System;

use super::{Failure, Instance, Interface, Outcome};
use crate::ffi::*;
use crate::fsm::Phase;
use crate::layout::{Causality, Role, VarType, Variability, Variable};

fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
    }
}

impl<S: System + 'static> Instance<S> {
    /// The variable index of value reference `vr` of base type `ty`.
    pub(super) fn index(&self, ty: VarType, vr: u32, what: &str) -> Outcome<usize> {
        self.layout.index_of(ty, vr).ok_or_else(|| {
            let n = match ty {
                VarType::Real => self.layout.real_vrs.len(),
                VarType::Integer => self.layout.integer_vrs.len(),
                VarType::Boolean => self.layout.boolean_vrs.len(),
            };
            Failure::usage(format!(
                "{what}: value reference {vr} is not a {} variable of {} ({} value references are 0..{n})",
                type_name(ty),
                self.name(),
                type_name(ty),
            ))
        })
    }

    pub(super) fn real_var(&self, vr: u32, what: &str) -> Outcome<&Variable> {
        Ok(&self.layout.variables[self.index(VarType::Real, vr, what)?])
    }

    pub(super) fn compute_outputs(&mut self) -> Outcome<()> {
        let (t, x) = (self.sim.time(), self.sim.state());
        self.sim
            .system()
            .output(t, x, &self.u, &mut self.y)
            .map_err(|e| Failure::model(format!("output: {e}")))?;
        if let Some(i) = self.y.iter().position(|v| !v.is_finite()) {
            return Err(Failure::model(format!(
                "output {i} ({}) is {} at t = {t}",
                self.out_name(i),
                self.y[i],
            )));
        }
        Ok(())
    }

    fn out_name(&self, i: usize) -> String {
        self.layout
            .variables
            .iter()
            .find(|v| v.role == Role::Output(i))
            .map(|v| v.name.clone())
            .unwrap_or_default()
    }

    pub(super) fn compute_derivatives(&mut self) -> Outcome<()> {
        if self.layout.nc == 0 {
            return Ok(());
        }
        self.sim
            .derivatives(&mut self.xdot)
            .map_err(|e| Failure::model(format!("dynamics: {e}")))
    }

    pub(super) fn compute_indicators(&mut self) -> Outcome<()> {
        if self.layout.nz == 0 {
            return Ok(());
        }
        self.sim
            .zero_crossings(&mut self.z)
            .map_err(|e| Failure::model(format!("zero crossings: {e}")))
    }

    fn value_of(&self, role: Role) -> f64 {
        match role {
            Role::Input(i) => self.u[i],
            Role::Output(i) => self.y[i],
            Role::ContinuousState(i) | Role::DiscreteState(i) => self.sim.state()[i],
            Role::Derivative(i) => self.xdot[i],
            Role::Parameter(i) => self.params[i],
        }
    }

    /// Checks the value references (no allocation) and computes what they need.
    fn prepare_get(&mut self, vrs: &[u32], ty: VarType, what: &str) -> Outcome<()> {
        let (mut need_y, mut need_dx) = (false, false);
        for &vr in vrs {
            let k = self.index(ty, vr, what)?;
            match self.layout.variables[k].role {
                Role::Output(_) => need_y = true,
                Role::Derivative(_) => need_dx = true,
                _ => {}
            }
        }
        if need_y {
            self.compute_outputs()?;
        }
        if need_dx {
            self.compute_derivatives()?;
        }
        Ok(())
    }

    /// Reads the variables `vrs` of base type `ty` as f64 into `out`.
    fn get_values(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        mut out: impl FnMut(usize, f64),
        what: &str,
    ) -> Outcome {
        self.prepare_get(vrs, ty, what)?;
        for (j, &vr) in vrs.iter().enumerate() {
            let k = self
                .layout
                .index_of(ty, vr)
                .expect("checked by prepare_get");
            out(j, self.value_of(self.layout.variables[k].role));
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Outcome {
        self.get_values(VarType::Real, vrs, |j, v| values[j] = v, "fmi2GetReal")
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Outcome {
        self.get_values(
            VarType::Integer,
            vrs,
            |j, v| values[j] = v.round() as i32,
            "fmi2GetInteger",
        )
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [fmi2Boolean]) -> Outcome {
        self.get_values(
            VarType::Boolean,
            vrs,
            |j, v| values[j] = fmi2Boolean::from(v != 0.0),
            "fmi2GetBoolean",
        )
    }

    fn check_settable(&self, v: &Variable, value: f64, call: &str) -> Outcome<()> {
        let before_init = matches!(self.phase, Phase::Instantiated | Phase::InitializationMode);
        let ok = match v.causality {
            Causality::Input => true,
            Causality::Parameter => {
                before_init
                    || (v.variability == Variability::Tunable
                        && matches!(self.phase, Phase::EventMode | Phase::StepComplete))
            }
            Causality::Local => {
                before_init && matches!(v.role, Role::ContinuousState(_) | Role::DiscreteState(_))
            }
            Causality::Output => false,
        };
        if !ok {
            let why = match (v.causality, v.role) {
                (Causality::Output, _) | (_, Role::Derivative(_)) => {
                    "it is calculated by the model".to_string()
                }
                (Causality::Parameter, _) if v.variability == Variability::Fixed => {
                    "a fixed parameter can be set only before fmi2ExitInitializationMode".into()
                }
                (Causality::Parameter, _) => {
                    "a tunable parameter can be set only in Event Mode or between steps".into()
                }
                _ => "a state's start value can be set only before fmi2ExitInitializationMode (in Continuous-Time Mode use fmi2SetContinuousStates)".into(),
            };
            return Err(Failure::usage(format!(
                "{call}: cannot set '{}' in state {}: {why}",
                v.name, self.phase
            )));
        }
        if value.is_nan() || (v.causality != Causality::Parameter && !value.is_finite()) {
            return Err(Failure::usage(format!(
                "{call}: value {value} for '{}' is not finite; the value is unchanged",
                v.name
            )));
        }
        Ok(())
    }

    fn set_value(&mut self, k: usize, value: f64) -> Outcome<()> {
        match self.layout.variables[k].role {
            Role::Input(i) => {
                self.u[i] = value;
                if self.interface == Interface::ModelExchange {
                    // The master integrates: the input holds from now on, and the master
                    // looks for the events it causes through the indicators.
                    self.sim.set_input_unchecked(&self.u);
                }
            }
            Role::ContinuousState(i) | Role::DiscreteState(i) => self.sim.state_mut()[i] = value,
            Role::Parameter(i) => {
                if self.params[i].to_bits() != value.to_bits() {
                    self.sim.set_parameter(i, value).map_err(|e| {
                        Failure::usage(format!(
                            "setting parameter '{}': {e}",
                            self.layout.variables[k].name
                        ))
                    })?;
                    self.params[i] = value;
                }
            }
            Role::Output(_) | Role::Derivative(_) => unreachable!("checked by check_settable"),
        }
        Ok(())
    }

    /// Sets the variables `vrs` of base type `ty` to `value(j)`: all are checked first.
    fn set_values(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        value: impl Fn(usize) -> f64,
        call: &str,
    ) -> Outcome {
        for (j, &vr) in vrs.iter().enumerate() {
            let k = self.index(ty, vr, call)?;
            self.check_settable(&self.layout.variables[k], value(j), call)?;
        }
        for (j, &vr) in vrs.iter().enumerate() {
            let k = self.layout.index_of(ty, vr).expect("checked above");
            self.set_value(k, value(j))?;
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        self.set_values(VarType::Real, vrs, |j| values[j], "fmi2SetReal")
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Outcome {
        self.set_values(
            VarType::Integer,
            vrs,
            |j| f64::from(values[j]),
            "fmi2SetInteger",
        )
    }

    /// `fmi2SetBoolean` (any nonzero value is true).
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> Outcome {
        self.set_values(
            VarType::Boolean,
            vrs,
            |j| f64::from(u8::from(values[j] != 0)),
            "fmi2SetBoolean",
        )
    }
}
