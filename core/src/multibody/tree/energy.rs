//! Energies and the centre of mass.

use super::{MultibodyTree, Workspace, NONE};
use crate::error::Result;
use crate::multibody::spatial::Motion;
use nalgebra::Vector3;

impl MultibodyTree {
    /// The world position (m) of the centre of mass of all links but the world at `q`.
    /// The origin if the total mass is zero.
    pub fn center_of_mass(&self, q: &[f64], ws: &mut Workspace) -> Result<Vector3<f64>> {
        self.check_len("positions", q.len(), self.num_dofs())?;
        ws.ensure(self.num_dofs(), self.num_rows);
        self.kinematics_pass(q, ws);
        let mut m = self.world_inertia.mass;
        let mut h = self.world_inertia.h;
        for (i, b) in self.bodies.iter().enumerate() {
            m += b.inertia.mass;
            h += ws.rot_w[i] * b.inertia.h + ws.pos_w[i] * b.inertia.mass;
        }
        Ok(if m > 0.0 { h / m } else { Vector3::zeros() })
    }

    /// The kinetic energy `½ vᵀ H(q) v` (J) at `q`, `v` (`n` each).
    pub fn kinetic_energy(&self, q: &[f64], v: &[f64], ws: &mut Workspace) -> Result<f64> {
        self.check_len("positions", q.len(), self.num_dofs())?;
        self.check_len("velocities", v.len(), self.num_dofs())?;
        ws.ensure(self.num_dofs(), self.num_rows);
        self.joint_transforms(q, ws);
        let mut t = 0.0;
        for (i, b) in self.bodies.iter().enumerate() {
            let vp = if b.parent == NONE {
                Motion::ZERO
            } else {
                ws.v[b.parent]
            };
            let vi = ws.xup[i].apply_motion(&vp) + b.subspace(v[i]);
            ws.v[i] = vi;
            t += b.inertia.kinetic_energy(&vi);
        }
        Ok(t)
    }

    /// The gravitational potential energy `V(q) = -Σ m_i gᵀ c_i` (J) of all links but the world
    /// (zero at the world origin), at `q` (`n`).
    pub fn potential_energy(&self, q: &[f64], ws: &mut Workspace) -> Result<f64> {
        let c = self.center_of_mass(q, ws)?;
        Ok(-self.total_mass() * self.gravity.dot(&c))
    }
}
