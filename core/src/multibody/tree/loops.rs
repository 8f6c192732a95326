//! Loop closures: position constraints `phi(q) = 0` between frames on two links, their
//! Jacobian, and the constrained accelerations by Lagrange multipliers.

use super::{iso_parts, LoopData, MultibodyTree, Workspace, NONE};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// What a loop closure constrains between its two frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoopKind {
    /// The frame origins coincide (a ball joint): 3 position rows.
    Ball,
    /// The origins coincide and `axis` (a unit vector, the same in both frames) is aligned
    /// (a revolute joint): 3 position rows + 2 orientation rows.
    Revolute {
        /// Hinge axis, in the frames' coordinates.
        axis: Vector3<f64>,
    },
    /// The frames coincide (a weld): 3 position rows + 3 orientation rows.
    Weld,
}

/// A loop closure: a joint that closes a kinematic loop, given as a constraint between a frame
/// on link `link_a` and a frame on link `link_b` instead of a tree joint. The constraint rows
/// are `phi(q) = 0`: the position of frame B's origin minus frame A's, in world coordinates,
/// and orientation rows (dot products of frame axes, see [`LoopKind`]). Rows that vanish
/// identically (e.g. the out-of-plane rows of a planar linkage) are detected by sampling the
/// configuration space on [`MultibodyTree::add_loop_closure`] and dropped.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopClosure {
    /// Name (for errors and constraint descriptions).
    pub name: String,
    /// Kind.
    pub kind: LoopKind,
    /// Link carrying frame A (`world` allowed).
    pub link_a: String,
    /// Pose of frame A in `link_a`'s frame.
    pub frame_a: Isometry3<f64>,
    /// Link carrying frame B.
    pub link_b: String,
    /// Pose of frame B in `link_b`'s frame.
    pub frame_b: Isometry3<f64>,
}

impl LoopClosure {
    /// A closure of `kind` between frame A (pose `frame_a` in `link_a`'s frame) and frame B
    /// (pose `frame_b` in `link_b`'s frame).
    pub fn new(
        name: impl Into<String>,
        kind: LoopKind,
        link_a: impl Into<String>,
        frame_a: Isometry3<f64>,
        link_b: impl Into<String>,
        frame_b: Isometry3<f64>,
    ) -> Self {
        LoopClosure {
            name: name.into(),
            kind,
            link_a: link_a.into(),
            frame_a,
            link_b: link_b.into(),
            frame_b,
        }
    }

    /// A ball closure (frame origins coincide) between the points `point_a` on `link_a` and
    /// `point_b` on `link_b` (m, link coordinates).
    pub fn ball(
        name: impl Into<String>,
        link_a: impl Into<String>,
        point_a: Vector3<f64>,
        link_b: impl Into<String>,
        point_b: Vector3<f64>,
    ) -> Self {
        LoopClosure {
            name: name.into(),
            kind: LoopKind::Ball,
            link_a: link_a.into(),
            frame_a: Isometry3::from_parts(Translation3::from(point_a), UnitQuaternion::identity()),
            link_b: link_b.into(),
            frame_b: Isometry3::from_parts(Translation3::from(point_b), UnitQuaternion::identity()),
        }
    }
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}

impl MultibodyTree {
    // ----------------------------------------------------------------------------------
    // Loop closures.

    /// The loop closures, in the order added.
    pub fn loop_closures(&self) -> Vec<LoopClosure> {
        self.loops.iter().map(|l| l.spec.clone()).collect()
    }

    /// Number of loop-closure constraint rows `m` (after dropping identically vanishing ones).
    pub fn num_constraint_rows(&self) -> usize {
        self.num_rows
    }

    /// Sets the Baumgarte stabilization gains `alpha, beta >= 0` (1/s) of the loop-closure
    /// constraints: the forward dynamics enforce `phi'' + 2 alpha phi' + beta² phi = 0`.
    /// Both are 0 by default (exact constraint accelerations; drift is then left to the
    /// integrator's projection onto the [`constraints`](crate::System::constraints)).
    pub fn set_constraint_stabilization(&mut self, alpha: f64, beta: f64) -> Result<()> {
        if !(alpha >= 0.0 && beta >= 0.0 && alpha.is_finite() && beta.is_finite()) {
            return Err(Error::invalid(
                &self.name,
                format!("stabilization gains must be finite and >= 0, got {alpha}, {beta}"),
            ));
        }
        self.baumgarte = (alpha, beta);
        Ok(())
    }

    /// Adds a loop closure. Errors name the closure and a missing link, or a revolute axis
    /// of zero length. Rows that vanish identically over the configuration space are dropped.
    pub fn add_loop_closure(&mut self, closure: LoopClosure) -> Result<()> {
        // A link index, or None for the world (also when no link is called "world").
        let find = |link: &str| -> Result<Option<usize>> {
            match self.link_index(link) {
                Some(i) => Ok(Some(i)),
                None if link == "world" => Ok(None),
                None => Err(Error::invalid(
                    &self.name,
                    format!(
                        "loop joint '{}' references the missing link '{link}'",
                        closure.name
                    ),
                )),
            }
        };
        let la = find(&closure.link_a)?;
        let lb = find(&closure.link_b)?;
        if self.loops.iter().any(|l| l.spec.name == closure.name) {
            return Err(Error::invalid(
                &self.name,
                format!("loop joint '{}' is declared twice", closure.name),
            ));
        }
        let attach = |li: Option<usize>, frame: &Isometry3<f64>| match li {
            Some(li) => {
                let l = &self.links[li];
                let (r, p) = iso_parts(&(l.pose_in_body * frame));
                (l.body.unwrap_or(NONE), r, p)
            }
            None => {
                let (r, p) = iso_parts(frame);
                (NONE, r, p)
            }
        };
        let (body_a, rot_a, pos_a) = attach(la, &closure.frame_a);
        let (body_b, rot_b, pos_b) = attach(lb, &closure.frame_b);
        let pairs = match closure.kind {
            LoopKind::Ball => Vec::new(),
            LoopKind::Revolute { axis } => {
                if axis.iter().any(|x| !x.is_finite()) || axis.norm() <= 1e-12 {
                    return Err(Error::invalid(
                        &self.name,
                        format!("loop joint '{}' has a zero axis", closure.name),
                    ));
                }
                let n = axis.normalize();
                let t = if n.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                let u1 = n.cross(&t).normalize();
                let u2 = n.cross(&u1);
                vec![(u1, n), (u2, n)]
            }
            LoopKind::Weld => vec![
                (Vector3::y(), Vector3::z()),
                (Vector3::z(), Vector3::x()),
                (Vector3::x(), Vector3::y()),
            ],
        };
        let rows = 3 + pairs.len();
        let mut data = LoopData {
            spec: closure,
            body_a,
            rot_a,
            pos_a,
            body_b,
            rot_b,
            pos_b,
            pairs,
            active: vec![true; rows],
        };
        // Sample the configuration space for rows that vanish identically.
        let n = self.num_dofs();
        let mut ws = Workspace::new(n, 0);
        let mut rng = Lcg(0x5eed_1234_abcd_0001);
        let mut live = vec![false; rows];
        let mut q = vec![0.0; n];
        let mut phi = vec![0.0; rows];
        let mut jac = DMatrix::zeros(6, n);
        for _ in 0..8 {
            for qi in q.iter_mut() {
                *qi = 3.0 * rng.next();
            }
            self.kinematics_pass(&q, &mut ws);
            self.loop_rows(&data, &ws, &mut phi, &mut jac, None);
            for r in 0..rows {
                let scale = 1e-10;
                if phi[r].abs() > scale || jac.row(r).amax() > scale {
                    live[r] = true;
                }
            }
        }
        data.active = live;
        self.loops.push(data);
        self.num_rows = self
            .loops
            .iter()
            .map(|l| l.active.iter().filter(|&&a| a).count())
            .sum();
        Ok(())
    }

    /// All rows of one closure (active or not): position error, Jacobian (into the first rows of
    /// the `6 x n` matrix `jac`), and optionally the
    /// velocity-product term `Jdot v` (needs `ws.v` and `ws.a` from an RNEA pass at
    /// `vdot = 0`, `a` including the gravity offset, which is removed here).
    fn loop_rows(
        &self,
        l: &LoopData,
        ws: &Workspace,
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
        gamma: Option<&mut [f64]>,
    ) {
        let pose = |b: usize, r: &Matrix3<f64>, p: &Vector3<f64>| {
            if b == NONE {
                (*r, *p)
            } else {
                (ws.rot_w[b] * r, ws.pos_w[b] + ws.rot_w[b] * p)
            }
        };
        let (ra, pa) = pose(l.body_a, &l.rot_a, &l.pos_a);
        let (rb, pb) = pose(l.body_b, &l.rot_b, &l.pos_b);
        let d = pb - pa;
        phi[0] = d.x;
        phi[1] = d.y;
        phi[2] = d.z;
        let world_pairs: [(Vector3<f64>, Vector3<f64>); 3] = {
            let mut w = [(Vector3::zeros(), Vector3::zeros()); 3];
            for (k, (ua, ub)) in l.pairs.iter().enumerate() {
                w[k] = (ra * ua, rb * ub);
            }
            w
        };
        let np = l.pairs.len();
        for (k, (u, w)) in world_pairs.iter().take(np).enumerate() {
            phi[3 + k] = u.dot(w);
        }
        jac.fill(0.0);
        for (side, body, point) in [(1.0, l.body_b, pb), (-1.0, l.body_a, pa)] {
            let mut j = body;
            while j != NONE {
                let b = &self.bodies[j];
                let axis_w = ws.rot_w[j] * b.axis;
                let (ang, lin) = if b.prismatic {
                    (Vector3::zeros(), axis_w)
                } else {
                    (axis_w, axis_w.cross(&(point - ws.pos_w[j])))
                };
                for r in 0..3 {
                    jac[(r, j)] += side * lin[r];
                }
                for (k, (u, w)) in world_pairs.iter().take(np).enumerate() {
                    jac[(3 + k, j)] += side * w.cross(u).dot(&ang);
                }
                j = b.parent;
            }
        }
        if let Some(gamma) = gamma {
            // Point accelerations and angular velocities/accelerations at vdot = 0, no gravity.
            let g = self.gravity;
            let state =
                |b: usize, r_local: &Vector3<f64>| -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
                    if b == NONE {
                        return (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
                    }
                    let rw = &ws.rot_w[b];
                    let v = &ws.v[b];
                    let a_lin = ws.a[b].lin + rw.tr_mul(&g);
                    let a_ang = ws.a[b].ang;
                    let vp = v.lin + v.ang.cross(r_local);
                    let acc = a_lin + a_ang.cross(r_local) + v.ang.cross(&vp);
                    (rw * acc, rw * v.ang, rw * a_ang)
                };
            let (acc_a, wa, aa) = state(l.body_a, &l.pos_a);
            let (acc_b, wb, ab) = state(l.body_b, &l.pos_b);
            let dacc = acc_b - acc_a;
            gamma[0] = dacc.x;
            gamma[1] = dacc.y;
            gamma[2] = dacc.z;
            for (k, (u, w)) in world_pairs.iter().take(np).enumerate() {
                let c = w.cross(u);
                gamma[3 + k] = (ab - aa).dot(&c)
                    + (wb - wa).dot(&(wb.cross(w).cross(u) + w.cross(&wa.cross(u))));
            }
        }
    }

    /// Stacks the active rows of all closures: `phi` (`m`), `J` (`m x n`) and optionally
    /// `Jdot v` (`m`).
    fn stack_rows(
        &self,
        ws: &mut Workspace,
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
        mut gamma: Option<&mut [f64]>,
    ) {
        let n = self.num_dofs();
        let mut row = 0;
        let mut p6 = [0.0; 6];
        let mut g6 = [0.0; 6];
        let mut j6 = std::mem::replace(&mut ws.j6, DMatrix::zeros(0, 0));
        for l in &self.loops {
            let rows = l.active.len();
            self.loop_rows(
                l,
                ws,
                &mut p6[..rows],
                &mut j6,
                gamma.as_ref().map(|_| &mut g6[..rows]),
            );
            for r in (0..rows).filter(|&r| l.active[r]) {
                phi[row] = p6[r];
                for c in 0..n {
                    jac[(row, c)] = j6[(r, c)];
                }
                if let Some(g) = gamma.as_deref_mut() {
                    g[row] = g6[r];
                }
                row += 1;
            }
        }
        ws.j6 = j6;
    }

    /// Projects `vdot` (the unconstrained accelerations, `H` factored in `ws.h`) onto the
    /// constraint manifold's acceleration level.
    pub(super) fn constrain_accelerations(&self, v: &[f64], ws: &mut Workspace, vdot: &mut [f64]) {
        let n = self.num_dofs();
        let m = self.num_rows;
        let mut phi = std::mem::take(&mut ws.phi);
        let mut gamma = std::mem::take(&mut ws.gamma);
        let mut jc = std::mem::take(&mut ws.jc);
        self.stack_rows(ws, &mut phi, &mut jc, Some(&mut gamma));
        let (alpha, beta) = self.baumgarte;
        // rhs = -(J vdot_free + Jdot v + 2 alpha J v + beta² phi)
        let mut lambda = std::mem::take(&mut ws.lambda);
        for r in 0..m {
            let mut jv = 0.0;
            let mut ja = 0.0;
            for c in 0..n {
                jv += jc[(r, c)] * v[c];
                ja += jc[(r, c)] * vdot[c];
            }
            lambda[r] = -(ja + gamma[r] + 2.0 * alpha * jv + beta * beta * phi[r]);
        }
        // Y = H⁻¹ Jᵀ, A = J Y.
        let mut y = std::mem::take(&mut ws.y);
        let mut col = std::mem::take(&mut ws.col);
        for r in 0..m {
            for c in 0..n {
                col[c] = jc[(r, c)];
            }
            self.ltl_solve(&ws.h, &mut col);
            for c in 0..n {
                y[(c, r)] = col[c];
            }
        }
        ws.col = col;
        let a = &mut ws.amat;
        for r in 0..m {
            for s in 0..=r {
                let mut acc = 0.0;
                for c in 0..n {
                    acc += jc[(r, c)] * y[(c, s)];
                }
                a[(r, s)] = acc;
                a[(s, r)] = acc;
            }
        }
        ldlt_solve_psd(a, &mut lambda);
        for c in 0..n {
            let mut acc = 0.0;
            for r in 0..m {
                acc += y[(c, r)] * lambda[r];
            }
            vdot[c] += acc;
        }
        ws.y = y;
        ws.lambda = lambda;
        ws.phi = phi;
        ws.gamma = gamma;
        ws.jc = jc;
    }

    /// Writes the loop-closure constraints at `q`: position rows `phi(q)` (`m`) and, if `v`
    /// is given, velocity rows `J(q) v` (`m` more), into `out` (`m` or `2 m`).
    pub fn loop_constraints(
        &self,
        q: &[f64],
        v: Option<&[f64]>,
        ws: &mut Workspace,
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.num_dofs();
        let m = self.num_rows;
        self.check_len("positions", q.len(), n)?;
        self.check_len(
            "constraints",
            out.len(),
            if v.is_some() { 2 * m } else { m },
        )?;
        ws.ensure(n, m);
        if m == 0 {
            return Ok(());
        }
        self.kinematics_pass(q, ws);
        let mut jc = std::mem::take(&mut ws.jc);
        self.stack_rows(ws, &mut out[..m], &mut jc, None);
        if let Some(v) = v {
            self.check_len("velocities", v.len(), n)?;
            for r in 0..m {
                out[m + r] = (0..n).map(|c| jc[(r, c)] * v[c]).sum();
            }
        }
        ws.jc = jc;
        Ok(())
    }

    /// The loop-closure constraint Jacobian `J(q) = dphi/dq` (`m x n`).
    pub fn loop_constraint_jacobian(&self, q: &[f64], ws: &mut Workspace) -> Result<DMatrix<f64>> {
        let n = self.num_dofs();
        self.check_len("positions", q.len(), n)?;
        ws.ensure(n, self.num_rows);
        self.kinematics_pass(q, ws);
        let mut phi = vec![0.0; self.num_rows];
        let mut jc = DMatrix::zeros(self.num_rows, n);
        self.stack_rows(ws, &mut phi, &mut jc, None);
        Ok(jc)
    }
}

/// Solves `A x = b` in place for a symmetric positive semi-definite `A` (overwritten by its
/// `LDLᵀ` factors) and a consistent `b`, skipping pivots that vanish (redundant rows get
/// `x_i = 0`).
fn ldlt_solve_psd(a: &mut DMatrix<f64>, b: &mut [f64]) {
    let m = b.len();
    let scale = (0..m).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    let tol = 1e-12 * scale.max(f64::MIN_POSITIVE);
    for j in 0..m {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)] * a[(k, k)];
        }
        if d <= tol {
            a[(j, j)] = 0.0;
            for i in j + 1..m {
                a[(i, j)] = 0.0;
            }
            continue;
        }
        a[(j, j)] = d;
        for i in j + 1..m {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)] * a[(k, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    for i in 0..m {
        for k in 0..i {
            b[i] -= a[(i, k)] * b[k];
        }
    }
    for i in 0..m {
        let d = a[(i, i)];
        b[i] = if d > 0.0 { b[i] / d } else { 0.0 };
    }
    for i in (0..m).rev() {
        for k in i + 1..m {
            b[i] -= a[(k, i)] * b[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psd_solve_skips_redundant_rows() {
        // A = [1 1; 1 1] (rank 1), b consistent.
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let mut b = [2.0, 2.0];
        ldlt_solve_psd(&mut a, &mut b);
        assert!((b[0] + b[1] - 2.0).abs() < 1e-15);
        let mut a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let mut b = [2.0, 1.0];
        ldlt_solve_psd(&mut a, &mut b);
        assert!(
            (4.0 * b[0] + 2.0 * b[1] - 2.0).abs() < 1e-14
                && (2.0 * b[0] + 3.0 * b[1] - 1.0).abs() < 1e-14
        );
    }
}
