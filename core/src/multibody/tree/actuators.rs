//! Actuators and the generalized forces of inputs, damping and friction.

use super::{Actuator, ActuatorData, MultibodyTree};
use crate::error::{Error, Result};
use nalgebra::DMatrix;

impl MultibodyTree {
    // ----------------------------------------------------------------------------------
    // Actuators.

    /// The actuators, in input order.
    pub fn actuators(&self) -> Vec<Actuator> {
        self.actuators.iter().map(|a| a.spec.clone()).collect()
    }

    /// Number of actuators (inputs) `nu`.
    pub fn num_actuators(&self) -> usize {
        self.actuators.len()
    }

    /// Replaces the actuators. Errors name an actuator on an unknown or fixed joint, a
    /// duplicate actuator name, or a zero or non-finite reduction.
    pub fn set_actuators(&mut self, actuators: Vec<Actuator>) -> Result<()> {
        let mut out = Vec::with_capacity(actuators.len());
        for (k, a) in actuators.into_iter().enumerate() {
            if out.iter().any(|o: &ActuatorData| o.spec.name == a.name) {
                return Err(Error::invalid(
                    &self.name,
                    format!("actuator '{}' is declared twice", a.name),
                ));
            }
            let Some(ji) = self.joint_index(&a.joint) else {
                return Err(Error::invalid(
                    &self.name,
                    format!(
                        "actuator '{}' drives the unknown joint '{}'",
                        a.name, a.joint
                    ),
                ));
            };
            let Some(dof) = self.joints[ji].dof else {
                return Err(Error::invalid(
                    &self.name,
                    format!("actuator '{}' drives the fixed joint '{}'", a.name, a.joint),
                ));
            };
            if !(a.reduction.is_finite() && a.reduction != 0.0) {
                return Err(Error::invalid(
                    &self.name,
                    format!(
                        "actuator '{}' (#{k}) has reduction {}: it must be finite and non-zero",
                        a.name, a.reduction
                    ),
                ));
            }
            let effort = self.joints[ji].limits.effort;
            let effort_limit = if effort.is_finite() && effort > 0.0 {
                effort / a.reduction.abs()
            } else {
                f64::INFINITY
            };
            out.push(ActuatorData {
                spec: a,
                dof,
                effort_limit,
            });
        }
        self.actuators = out;
        Ok(())
    }

    /// Makes exactly the named joints actuated, in that order, each by an actuator named after
    /// its joint with reduction 1 (the input matrix `B` then has one unit entry per column).
    pub fn set_actuated_joints(&mut self, joints: &[&str]) -> Result<()> {
        self.set_actuators(
            joints
                .iter()
                .map(|j| Actuator {
                    name: j.to_string(),
                    joint: j.to_string(),
                    reduction: 1.0,
                })
                .collect(),
        )
    }

    /// The input limits `|u_k| <= limit_k` of the actuators: the joint effort limit divided
    /// by `|reduction|`, infinite where the joint has no (or a zero) effort limit.
    pub fn actuator_effort_limits(&self) -> Vec<f64> {
        self.actuators.iter().map(|a| a.effort_limit).collect()
    }

    /// The input matrix `B` (`n x nu`): `tau = B u`.
    pub fn actuation_matrix(&self) -> DMatrix<f64> {
        let mut b = DMatrix::zeros(self.num_dofs(), self.num_actuators());
        for (k, a) in self.actuators.iter().enumerate() {
            b[(a.dof, k)] += a.spec.reduction;
        }
        b
    }

    /// Writes the joint-space forces of actuation, damping and friction:
    /// `tau = B u - b .* v - f .* tanh(v / v_s)` (`v`, `tau`: `n`; `u`: `nu`).
    pub fn generalized_forces(&self, v: &[f64], u: &[f64], tau: &mut [f64]) {
        let vs = self.friction_velocity;
        for (i, b) in self.bodies.iter().enumerate() {
            let j = &self.joints[b.joint];
            let mut t = -j.damping * v[i];
            if j.friction != 0.0 {
                t -= j.friction * (v[i] / vs).tanh();
            }
            tau[i] = t;
        }
        for (a, uk) in self.actuators.iter().zip(u) {
            tau[a.dof] += a.spec.reduction * uk;
        }
    }
}
