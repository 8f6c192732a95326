//! Dynamics: inverse dynamics and the bias terms by RNEA, the mass matrix by CRBA with its
//! sparse `LᵀL` factorization, forward dynamics by CRBA or by ABA.

use super::{MultibodyTree, Workspace, NONE};
use crate::error::{Error, Result};
use crate::multibody::spatial::{Force, Motion, RigidInertia, Transform};
use nalgebra::{DMatrix, Vector3};

impl MultibodyTree {
    // ----------------------------------------------------------------------------------
    // Dynamics.

    /// RNEA on the current kinematics: `tau = H vd + C v + G` (or without the gravity term).
    /// Leaves the body velocities in `ws.v` and accelerations (with the fictitious gravity
    /// acceleration of the base) in `ws.a`.
    fn rnea_pass(
        &self,
        v: &[f64],
        vd: Option<&[f64]>,
        gravity: bool,
        ws: &mut Workspace,
        tau: &mut [f64],
    ) {
        let a0 = Motion::new(
            Vector3::zeros(),
            if gravity {
                -self.gravity
            } else {
                Vector3::zeros()
            },
        );
        // The previous body's velocity and acceleration (the parent, in a chain) and the force
        // passed to the body processed next are carried in locals.
        let (mut vprev, mut aprev) = (Motion::ZERO, Motion::ZERO);
        for (i, b) in self.bodies.iter().enumerate() {
            let x = &ws.xup[i];
            let sqd = b.subspace(v[i]);
            let (vi, mut ai) = if b.parent == NONE {
                (sqd, x.apply_motion(&a0))
            } else {
                let (vp, ap) = if b.parent + 1 == i {
                    (vprev, aprev)
                } else {
                    (ws.v[b.parent], ws.a[b.parent])
                };
                let vi = x.apply_motion(&vp) + sqd;
                (vi, x.apply_motion(&ap) + vi.cross_motion(&sqd))
            };
            if let Some(vd) = vd {
                ai += b.subspace(vd[i]);
            }
            ws.v[i] = vi;
            ws.a[i] = ai;
            vprev = vi;
            aprev = ai;
            let iv = b.inertia.mul_motion(&vi);
            ws.f[i] = b.inertia.mul_motion(&ai) + vi.cross_force(&iv);
        }
        let mut carry = Force::ZERO;
        let mut carry_to = NONE;
        for (i, b) in self.bodies.iter().enumerate().rev() {
            let mut fi = ws.f[i];
            if carry_to == i {
                fi += carry;
                ws.f[i] = fi;
            }
            tau[i] = b.s_dot(&fi);
            if b.parent != NONE {
                let fp = ws.xup[i].inv_apply_force(&fi);
                if b.parent + 1 == i {
                    carry = fp;
                    carry_to = b.parent;
                } else {
                    ws.f[b.parent] += fp;
                }
            }
        }
    }

    /// CRBA on the current kinematics: writes the full (symmetric) mass matrix into `h`.
    fn crba_pass(&self, xup: &[Transform], ic: &mut [RigidInertia], h: &mut DMatrix<f64>) {
        let n = self.num_dofs();
        let hs = h.as_mut_slice();
        hs.fill(0.0);
        for (i, b) in self.bodies.iter().enumerate() {
            ic[i] = b.inertia;
        }
        // The composite inertia passed to the body processed next (the parent, in a chain) is
        // carried in a local rather than stored and reloaded at once.
        let mut carry = RigidInertia::ZERO;
        let mut carry_to = NONE;
        for (i, b) in self.bodies.iter().enumerate().rev() {
            let mut ici = ic[i];
            if carry_to == i {
                ici += carry;
            }
            let mut f = if b.prismatic {
                ici.mul_linear(&b.axis)
            } else {
                ici.mul_angular(&b.axis)
            };
            hs[i * n + i] = b.s_dot(&f);
            let mut j = i;
            while self.bodies[j].parent != NONE {
                f = xup[j].inv_apply_force(&f);
                j = self.bodies[j].parent;
                let hij = self.bodies[j].s_dot(&f);
                hs[j * n + i] = hij;
                hs[i * n + j] = hij;
            }
            if b.parent != NONE {
                let t = ici.transform_to_parent(&xup[i]);
                if b.parent + 1 == i {
                    carry = t;
                    carry_to = b.parent;
                } else {
                    ic[b.parent] += t;
                }
            }
        }
    }

    /// Featherstone's `LᵀL` factorization of `h` in place (lower triangle), `H = LᵀL`.
    /// Returns the degree of freedom at which `H` is found not positive definite.
    fn ltl_factor(&self, h: &mut DMatrix<f64>, diag: &mut [f64]) -> std::result::Result<(), usize> {
        let n = self.num_dofs();
        for k in 0..n {
            diag[k] = h[(k, k)];
        }
        for k in (0..n).rev() {
            let d = h[(k, k)];
            if !d.is_finite() || d <= 0.0 || d <= 1e-13 * diag[k].abs() {
                return Err(k);
            }
            let l = d.sqrt();
            h[(k, k)] = l;
            let mut i = self.bodies[k].parent;
            while i != NONE {
                h[(k, i)] /= l;
                i = self.bodies[i].parent;
            }
            let mut i = self.bodies[k].parent;
            while i != NONE {
                let hki = h[(k, i)];
                let mut j = i;
                while j != NONE {
                    h[(i, j)] -= hki * h[(k, j)];
                    j = self.bodies[j].parent;
                }
                i = self.bodies[i].parent;
            }
        }
        Ok(())
    }

    /// Solves `LᵀL x = b` in place (`x` holds `b` on entry).
    pub(super) fn ltl_solve(&self, l: &DMatrix<f64>, x: &mut [f64]) {
        let n = self.num_dofs();
        for k in (0..n).rev() {
            x[k] /= l[(k, k)];
            let xk = x[k];
            let mut i = self.bodies[k].parent;
            while i != NONE {
                x[i] -= l[(k, i)] * xk;
                i = self.bodies[i].parent;
            }
        }
        for k in 0..n {
            let mut s = x[k];
            let mut i = self.bodies[k].parent;
            while i != NONE {
                s -= l[(k, i)] * x[i];
                i = self.bodies[i].parent;
            }
            x[k] = s / l[(k, k)];
        }
    }

    fn not_pd_error(&self, dof: usize) -> Error {
        Error::invalid(
            &self.name,
            format!(
                "the mass matrix is not positive definite at joint '{}' (does the subtree it \
                 moves have zero inertia about or along its axis?)",
                self.dof_joint(dof).name
            ),
        )
    }

    /// Writes the mass matrix `H(q)` (`n x n`, symmetric positive definite, kg m² / kg) by
    /// the composite-rigid-body algorithm. `q`: `n`.
    pub fn mass_matrix(&self, q: &[f64], ws: &mut Workspace, h: &mut DMatrix<f64>) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        if h.shape() != (n, n) {
            return Err(Error::invalid(
                &self.name,
                format!("mass matrix output is {:?}, expected ({n}, {n})", h.shape()),
            ));
        }
        ws.ensure(n, self.num_rows);
        self.joint_transforms(q, ws);
        self.crba_pass(&ws.xup, &mut ws.ic, h);
        Ok(())
    }

    /// Inverse dynamics by recursive Newton-Euler: writes
    /// `tau = H(q) vdot + C(q, v) v + G(q)` (`n`; loop-closure forces not included).
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        v: &[f64],
        vdot: &[f64],
        ws: &mut Workspace,
        tau: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("velocities", v.len(), n)?;
        self.check_len("accelerations", vdot.len(), n)?;
        self.check_len("generalized forces", tau.len(), n)?;
        ws.ensure(n, self.num_rows);
        self.joint_transforms(q, ws);
        self.rnea_pass(v, Some(vdot), true, ws, tau);
        Ok(())
    }

    /// Writes the bias term `C(q, v) v + G(q)` (`n`), i.e. inverse dynamics at `vdot = 0`.
    pub fn bias_forces(
        &self,
        q: &[f64],
        v: &[f64],
        ws: &mut Workspace,
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("velocities", v.len(), n)?;
        self.check_len("bias forces", out.len(), n)?;
        ws.ensure(n, self.num_rows);
        self.joint_transforms(q, ws);
        self.rnea_pass(v, None, true, ws, out);
        Ok(())
    }

    /// Writes the Coriolis and centrifugal term `C(q, v) v` (`n`).
    pub fn coriolis_forces(
        &self,
        q: &[f64],
        v: &[f64],
        ws: &mut Workspace,
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("velocities", v.len(), n)?;
        self.check_len("Coriolis forces", out.len(), n)?;
        ws.ensure(n, self.num_rows);
        self.joint_transforms(q, ws);
        self.rnea_pass(v, None, false, ws, out);
        Ok(())
    }

    /// Writes the gravity term `G(q) = dV/dq` (`n`); the generalized force of gravity is
    /// `-G(q)`.
    pub fn gravity_forces(&self, q: &[f64], ws: &mut Workspace, out: &mut [f64]) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("gravity forces", out.len(), n)?;
        ws.ensure(n, self.num_rows);
        self.joint_transforms(q, ws);
        let mut v = std::mem::take(&mut ws.tau);
        v.iter_mut().for_each(|x| *x = 0.0);
        self.rnea_pass(&v, None, true, ws, out);
        ws.tau = v;
        Ok(())
    }

    /// Forward dynamics by CRBA and Featherstone's sparse `LᵀL` factorization: writes
    /// `vdot = H⁻¹ (tau - C v - G + Jᵀ lambda)` (`n`), where `tau` (`n`, N m or N) are the
    /// generalized forces and `lambda` the loop-closure forces that make
    /// `J vdot + Jdot v = -2 alpha J v - beta² phi` (see
    /// [`set_constraint_stabilization`](Self::set_constraint_stabilization)).
    ///
    /// Errors when `H` is not positive definite (naming the joint where the factorization
    /// fails).
    pub fn forward_dynamics(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        ws: &mut Workspace,
        vdot: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("velocities", v.len(), n)?;
        self.check_len("generalized forces", tau.len(), n)?;
        self.check_len("accelerations", vdot.len(), n)?;
        ws.ensure(n, self.num_rows);
        self.forward_dynamics_unchecked(q, v, tau, ws, vdot)
    }

    /// Forward dynamics with actuation and joint friction: writes
    /// `vdot = H⁻¹ (B u - b .* v - f .* tanh(v/v_s) - C v - G + Jᵀ lambda)`
    /// (`q`, `v`, `vdot`: `n`; `u`: `nu`). See [`forward_dynamics`](Self::forward_dynamics).
    pub fn actuated_forward_dynamics(
        &self,
        q: &[f64],
        v: &[f64],
        u: &[f64],
        ws: &mut Workspace,
        vdot: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("velocities", v.len(), n)?;
        self.check_len("inputs", u.len(), self.num_actuators())?;
        self.check_len("accelerations", vdot.len(), n)?;
        ws.ensure(n, self.num_rows);
        let mut tau = std::mem::take(&mut ws.tau);
        self.generalized_forces(v, u, &mut tau);
        let r = self.forward_dynamics_unchecked(q, v, &tau, ws, vdot);
        ws.tau = tau;
        r
    }

    fn forward_dynamics_unchecked(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        ws: &mut Workspace,
        vdot: &mut [f64],
    ) -> Result<()> {
        self.joint_transforms(q, ws);
        let mut bias = std::mem::take(&mut ws.bias);
        self.rnea_pass(v, None, true, ws, &mut bias);
        for i in 0..vdot.len() {
            vdot[i] = tau[i] - bias[i];
        }
        ws.bias = bias;
        self.crba_pass(&ws.xup, &mut ws.ic, &mut ws.h);
        if let Err(k) = self.ltl_factor(&mut ws.h, &mut ws.diag) {
            return Err(self.not_pd_error(k));
        }
        self.ltl_solve(&ws.h, vdot);
        if self.num_rows > 0 {
            self.world_poses(ws);
            self.constrain_accelerations(v, ws, vdot);
        }
        Ok(())
    }

    /// Forward dynamics by the articulated-body algorithm (Featherstone's Table 7.1), `O(n)`:
    /// writes `vdot = H⁻¹ (tau - C v - G)` (`n`). Unsupported with loop closures.
    pub fn forward_dynamics_aba(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        ws: &mut Workspace,
        vdot: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        self.check_len("velocities", v.len(), n)?;
        self.check_len("generalized forces", tau.len(), n)?;
        self.check_len("accelerations", vdot.len(), n)?;
        if !self.loops.is_empty() {
            return Err(Error::Unsupported {
                system: self.name.clone(),
                message: "the articulated-body algorithm does not handle loop closures; use forward_dynamics".into(),
            });
        }
        ws.ensure(n, self.num_rows);
        self.joint_transforms(q, ws);
        for (i, b) in self.bodies.iter().enumerate() {
            let sqd = b.subspace(v[i]);
            let vi = if b.parent == NONE {
                sqd
            } else {
                ws.xup[i].apply_motion(&ws.v[b.parent]) + sqd
            };
            ws.v[i] = vi;
            ws.c[i] = vi.cross_motion(&sqd);
            ws.ia[i] = b.inertia.to_matrix();
            ws.pa[i] = vi.cross_force(&b.inertia.mul_motion(&vi)).to_vector();
        }
        for (i, b) in self.bodies.iter().enumerate().rev() {
            let s = b.s6();
            let u6 = ws.ia[i] * s;
            let d = s.dot(&u6);
            if !d.is_finite() || d <= 0.0 {
                return Err(self.not_pd_error(i));
            }
            let ui = tau[i] - s.dot(&ws.pa[i]);
            ws.uvec[i] = u6;
            ws.dd[i] = d;
            ws.uu[i] = ui;
            if b.parent != NONE {
                let ia = ws.ia[i] - u6 * u6.transpose() / d;
                let pa = ws.pa[i] + ia * ws.c[i].to_vector() + u6 * (ui / d);
                let xm = ws.xup[i].to_motion_matrix();
                let ia_p = xm.transpose() * ia * xm;
                let pa_p = xm.transpose() * pa;
                ws.ia[b.parent] += ia_p;
                ws.pa[b.parent] += pa_p;
            }
        }
        let a0 = Motion::new(Vector3::zeros(), -self.gravity);
        for (i, b) in self.bodies.iter().enumerate() {
            let ap = if b.parent == NONE { a0 } else { ws.a[b.parent] };
            let a1 = ws.xup[i].apply_motion(&ap) + ws.c[i];
            let qdd = (ws.uu[i] - ws.uvec[i].dot(&a1.to_vector())) / ws.dd[i];
            vdot[i] = qdd;
            ws.a[i] = a1 + b.subspace(qdd);
        }
        Ok(())
    }
}
