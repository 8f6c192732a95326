//! Forward kinematics: joint transforms, world poses of bodies and links.

use super::{pose_to_iso, MultibodyTree, Workspace, NONE};
use crate::error::Result;
use crate::multibody::spatial::{axis_angle_matrix, Transform};
use nalgebra::{Isometry3, Matrix3, Vector3};

impl MultibodyTree {
    // ----------------------------------------------------------------------------------
    // Kinematics.

    /// The joint transforms `X_up` (parent body -> body) at `q`, into `ws.xup`.
    #[inline]
    pub(super) fn joint_transforms(&self, q: &[f64], ws: &mut Workspace) {
        for ((b, x), &qi) in self.bodies.iter().zip(ws.xup.iter_mut()).zip(q) {
            *x = if b.prismatic {
                Transform {
                    rot: b.x_tree.rot,
                    trans: b.x_tree.trans + b.axis_in_parent * qi,
                }
            } else {
                // E_J = Rot(axis, q)ᵀ = Rot(axis, -q), applied to the rows of E_T.
                Transform {
                    rot: rotate_rows(b.axis_kind, &b.axis, qi, &b.x_tree.rot),
                    trans: b.x_tree.trans,
                }
            };
        }
    }

    /// The world pose of every body from `ws.xup`, into `ws.rot_w`, `ws.pos_w`.
    pub(super) fn world_poses(&self, ws: &mut Workspace) {
        for (i, b) in self.bodies.iter().enumerate() {
            let x = ws.xup[i];
            if b.parent == NONE {
                ws.rot_w[i] = x.rot.transpose();
                ws.pos_w[i] = x.trans;
            } else {
                let rp = ws.rot_w[b.parent];
                ws.rot_w[i] = rp * x.rot.transpose();
                ws.pos_w[i] = ws.pos_w[b.parent] + rp * x.trans;
            }
        }
    }

    pub(super) fn kinematics_pass(&self, q: &[f64], ws: &mut Workspace) {
        self.joint_transforms(q, ws);
        self.world_poses(ws);
    }

    /// Writes the world pose of every link (indexed like [`links`](Self::links)) at
    /// configuration `q` (`n`) into `poses` (`links().len()`).
    pub fn link_poses_into(
        &self,
        q: &[f64],
        ws: &mut Workspace,
        poses: &mut [Isometry3<f64>],
    ) -> Result<()> {
        self.check_len("positions", q.len(), self.num_dofs())?;
        self.check_len("link poses", poses.len(), self.links.len())?;
        ws.ensure(self.num_dofs(), self.num_rows);
        self.kinematics_pass(q, ws);
        for (l, out) in self.links.iter().zip(poses.iter_mut()) {
            *out = match l.body {
                None => l.pose_in_body,
                Some(b) => pose_to_iso(&ws.rot_w[b], &ws.pos_w[b]) * l.pose_in_body,
            };
        }
        Ok(())
    }

    /// The world pose of every link (indexed like [`links`](Self::links)) at `q` (`n`).
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        let mut ws = self.workspace();
        let mut out = vec![Isometry3::identity(); self.links.len()];
        self.link_poses_into(q, &mut ws, &mut out)?;
        Ok(out)
    }
}

/// Classifies a unit axis: `±1, ±2, ±3` for exactly `±x, ±y, ±z`, else 0.
pub(super) fn axis_kind(a: &Vector3<f64>) -> i8 {
    for k in 0..3 {
        let others_zero = (0..3).all(|j| j == k || a[j] == 0.0);
        if others_zero && a[k] == 1.0 {
            return k as i8 + 1;
        }
        if others_zero && a[k] == -1.0 {
            return -(k as i8 + 1);
        }
    }
    0
}

/// `Rot(axis, -q) * m`: the rows of `m` rotated by the transposed joint rotation, with fast
/// paths for coordinate axes.
#[inline]
fn rotate_rows(kind: i8, axis: &Vector3<f64>, q: f64, m: &Matrix3<f64>) -> Matrix3<f64> {
    if kind == 0 {
        return axis_angle_matrix(axis, -q) * m;
    }
    let (mut s, c) = q.sin_cos();
    if kind < 0 {
        s = -s;
    }
    // Rot(e_k, -q) maps row i, row j (the two rows other than k, in cyclic order) to
    // c r_i + s r_j and -s r_i + c r_j.
    let (i, j) = match kind.unsigned_abs() {
        1 => (1, 2),
        2 => (2, 0),
        _ => (0, 1),
    };
    let mut out = *m;
    for col in 0..3 {
        let (a, b) = (m[(i, col)], m[(j, col)]);
        out[(i, col)] = c * a + s * b;
        out[(j, col)] = -s * a + c * b;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinate_axis_fast_paths_match_rodrigues() {
        let m = Matrix3::new(0.1, -0.7, 0.3, 0.9, 0.2, -0.4, -0.5, 0.6, 0.8);
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                let mut a = Vector3::zeros();
                a[k] = sign;
                let kind = axis_kind(&a);
                assert_eq!(kind, (k as i8 + 1) * sign as i8);
                for q in [0.0, 0.3, -2.1, 3.0] {
                    let fast = rotate_rows(kind, &a, q, &m);
                    let slow = axis_angle_matrix(&a, -q) * m;
                    assert!((fast - slow).amax() < 1e-15);
                }
            }
        }
        assert_eq!(axis_kind(&Vector3::new(0.6, 0.8, 0.0)), 0);
    }
}
