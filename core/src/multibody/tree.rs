//! The kinematic tree and its algorithms: forward kinematics, the mass matrix by the
//! composite-rigid-body algorithm (CRBA), inverse dynamics and the bias term by recursive
//! Newton-Euler (RNEA), forward dynamics by CRBA plus a sparse `LᵀL` factorization, or by the
//! articulated-body algorithm (ABA), energies and the centre of mass; plus loop closures as
//! position constraints `phi(q) = 0` enforced in the forward dynamics by Lagrange multipliers.
//!
//! The algorithms follow Featherstone, *Rigid Body Dynamics Algorithms* (2008): Table 5.1
//! (RNEA), Table 6.2 (CRBA), Tables 6.3/6.4 (the `LᵀL` factorization and solves that exploit
//! branch-induced sparsity), Table 7.1 (ABA), in body coordinates with gravity entered as a
//! fictitious acceleration of the base.
//!
//! Model: a fixed-base tree of links connected by revolute, continuous, prismatic and fixed
//! joints (URDF semantics: the child link frame coincides with the joint frame, which sits at
//! `origin` in the parent link frame; a revolute joint rotates the child about `axis`, a
//! prismatic one translates it along `axis`, both expressed in the joint frame). Fixed joints
//! are welded: their child links are lumped into the moving body they hang from. Each moving
//! joint has one degree of freedom, so positions and velocities have the same size `n`
//! (`q` in rad or m, `v = qdot` in rad/s or m/s) and are ordered like the moving joints in
//! the description, except that a parent joint always comes before its children.
//!
//! Equations of motion (the manipulator equations of the Drake manual):
//!
//! `H(q) vdot + C(q, v) v + G(q) = tau + J(q)ᵀ lambda`,
//!
//! with `H` the mass matrix, `C v` the Coriolis and centrifugal terms, `G = dV/dq` the gravity
//! term (`V` the potential energy), `tau` the generalized forces (N m or N), and `J` the
//! Jacobian of the loop-closure constraints.
//!
//! Hot paths take a [`Workspace`] (preallocated once with [`MultibodyTree::workspace`]) and
//! output slices, and do not allocate.

use super::spatial::{Force, Motion, RigidInertia, Transform};
use crate::error::{Error, Result};
use nalgebra::{
    DMatrix, Isometry3, Matrix3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6,
};
use std::collections::HashMap;

mod actuators;
mod dynamics;
mod energy;
mod kinematics;
mod loops;

use kinematics::axis_kind;
pub use loops::{LoopClosure, LoopKind};

const NONE: usize = usize::MAX;

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointType {
    /// Rotation about the axis, within position limits (one degree of freedom, rad).
    Revolute,
    /// Rotation about the axis without position limits (one degree of freedom, rad).
    Continuous,
    /// Translation along the axis (one degree of freedom, m).
    Prismatic,
    /// A weld (no degree of freedom).
    Fixed,
}

impl JointType {
    /// The URDF spelling (`"revolute"`, ...).
    pub fn as_str(&self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
        }
    }
}

/// Joint limits: positions `lower..=upper` (rad or m), effort (N m or N, a bound on
/// `|tau|`), velocity (rad/s or m/s, a bound on `|v|`). Absent limits are infinite.
///
/// Only the effort limit is used, as input limits of actuated joints
/// (see [`RigidBodyPlant`](super::RigidBodyPlant)); position and velocity limits are
/// recorded for users (planners, controllers) but not enforced by the dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m), `-inf` when absent.
    pub lower: f64,
    /// Upper position limit (rad or m), `+inf` when absent.
    pub upper: f64,
    /// Effort limit (N m or N), `+inf` when absent.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s), `+inf` when absent.
    pub velocity: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
        }
    }
}

/// Mass properties of a link (URDF `<inertial>`).
#[derive(Clone, Debug, PartialEq)]
pub struct Inertial {
    /// Mass (kg), `>= 0`.
    pub mass: f64,
    /// Pose of the inertial frame (origin at the centre of mass) in the link frame.
    pub origin: Isometry3<f64>,
    /// Rotational inertia about the centre of mass in the inertial frame's axes (kg m²);
    /// symmetric, positive semi-definite, principal moments obeying the triangle inequality.
    pub inertia: Matrix3<f64>,
}

/// A visual shape's geometry (URDF `<geometry>`), in metres.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A box of the given side lengths, centred on the visual origin.
    Box {
        /// Side lengths along x, y, z (m).
        size: [f64; 3],
    },
    /// A cylinder along the visual frame's z axis, centred on its origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A capsule along z (a cylinder with hemispherical caps).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylindrical part (m).
        length: f64,
    },
    /// A sphere centred on the visual origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file (the file name as written in the URDF, e.g. `package://...`).
    Mesh {
        /// File name.
        filename: String,
        /// Scale factors along x, y, z.
        scale: [f64; 3],
    },
}

/// A visual element of a link (for visualizers; no effect on the dynamics).
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// Optional name.
    pub name: Option<String>,
    /// Pose of the shape in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
    /// RGBA colour in `[0, 1]`, if the URDF gives one (inline or by a named `<material>`).
    pub color: Option<[f64; 4]>,
}

/// A link as given to [`MultibodyTree::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Unique name. The name `world` denotes the world frame (its inertial is ignored).
    pub name: String,
    /// Mass properties; `None` for a massless link (allowed only for links welded to another
    /// link or to the world: a moving body needs mass properties on at least one of its links).
    pub inertial: Option<Inertial>,
    /// Visual shapes.
    pub visuals: Vec<Visual>,
}

/// A joint as given to [`MultibodyTree::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Unique name; it names the joint's coordinates (`name` and `name_dot`).
    pub name: String,
    /// Joint type.
    pub joint_type: JointType,
    /// Parent link name (`world` for the world).
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame (= the child link frame at `q = 0`) in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Joint axis in the joint frame (normalized on construction; must be non-zero for
    /// moving joints).
    pub axis: Vector3<f64>,
    /// Limits.
    pub limits: JointLimits,
    /// Viscous damping coefficient `b >= 0` (N m s/rad or N s/m): force `-b v`.
    pub damping: f64,
    /// Coulomb friction `f >= 0` (N m or N): force `-f tanh(v / v_s)` (see
    /// [`MultibodyTree::set_friction_velocity`]).
    pub friction: f64,
}

/// A link of a built tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Name.
    pub name: String,
    /// Mass properties (as given).
    pub inertial: Option<Inertial>,
    /// Visual shapes.
    pub visuals: Vec<Visual>,
    /// Index (into [`MultibodyTree::joints`]) of the joint whose child this link is; `None`
    /// for the root.
    pub parent_joint: Option<usize>,
    /// The degree of freedom (body) this link moves with; `None` for links fixed to the world.
    pub body: Option<usize>,
    /// Pose of this link's frame in the frame of its body (the child link of joint
    /// `body`), or in the world frame when `body` is `None`.
    pub pose_in_body: Isometry3<f64>,
}

/// A joint of a built tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Joint type.
    pub joint_type: JointType,
    /// Parent link index (into [`MultibodyTree::links`]).
    pub parent_link: usize,
    /// Child link index.
    pub child_link: usize,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Limits.
    pub limits: JointLimits,
    /// Viscous damping (N m s/rad or N s/m).
    pub damping: f64,
    /// Coulomb friction (N m or N).
    pub friction: f64,
    /// Index of this joint's coordinate in `q` and `v`; `None` for fixed joints.
    pub dof: Option<usize>,
}

/// An actuator: input `u_k` produces the generalized force `reduction * u_k` on its joint
/// (ROS `SimpleTransmission` semantics: `mechanicalReduction` scales actuator effort to joint
/// effort). Its input limit is the joint's effort limit divided by `|reduction|`.
#[derive(Clone, Debug, PartialEq)]
pub struct Actuator {
    /// Name; it names the input coordinate.
    pub name: String,
    /// Name of the (moving) joint it drives.
    pub joint: String,
    /// Mechanical reduction (finite, non-zero; 1 for direct drive).
    pub reduction: f64,
}

/// Preallocated scratch memory for the algorithms of one [`MultibodyTree`]. Create it with
/// [`MultibodyTree::workspace`]; it resizes itself (allocating) only if the tree's number of
/// constraint rows changed since. A workspace may be reused for any number of calls, but by
/// one thread at a time.
#[derive(Clone, Debug)]
pub struct Workspace {
    n: usize,
    m: usize,
    xup: Vec<Transform>,
    rot_w: Vec<Matrix3<f64>>,
    pos_w: Vec<Vector3<f64>>,
    v: Vec<Motion>,
    a: Vec<Motion>,
    f: Vec<Force>,
    ic: Vec<RigidInertia>,
    // ABA
    ia: Vec<Matrix6<f64>>,
    pa: Vec<Vector6<f64>>,
    uvec: Vec<Vector6<f64>>,
    dd: Vec<f64>,
    uu: Vec<f64>,
    c: Vec<Motion>,
    // generalized vectors and matrices
    h: DMatrix<f64>,
    diag: Vec<f64>,
    bias: Vec<f64>,
    tau: Vec<f64>,
    col: Vec<f64>,
    // constraints
    jc: DMatrix<f64>,
    j6: DMatrix<f64>,
    y: DMatrix<f64>,
    amat: DMatrix<f64>,
    phi: Vec<f64>,
    gamma: Vec<f64>,
    lambda: Vec<f64>,
}

impl Workspace {
    fn new(n: usize, m: usize) -> Self {
        Workspace {
            n,
            m,
            xup: vec![Transform::IDENTITY; n],
            rot_w: vec![Matrix3::identity(); n],
            pos_w: vec![Vector3::zeros(); n],
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            ic: vec![RigidInertia::ZERO; n],
            ia: vec![Matrix6::zeros(); n],
            pa: vec![Vector6::zeros(); n],
            uvec: vec![Vector6::zeros(); n],
            dd: vec![0.0; n],
            uu: vec![0.0; n],
            c: vec![Motion::ZERO; n],
            h: DMatrix::zeros(n, n),
            diag: vec![0.0; n],
            bias: vec![0.0; n],
            tau: vec![0.0; n],
            col: vec![0.0; n],
            jc: DMatrix::zeros(m, n),
            j6: DMatrix::zeros(6, n),
            y: DMatrix::zeros(n, m),
            amat: DMatrix::zeros(m, m),
            phi: vec![0.0; m],
            gamma: vec![0.0; m],
            lambda: vec![0.0; m],
        }
    }

    fn ensure(&mut self, n: usize, m: usize) {
        if self.n != n || self.m != m {
            *self = Workspace::new(n, m);
        }
    }
}

/// A moving body: the degree of freedom of one non-fixed joint and the links welded to it.
#[derive(Clone, Debug)]
struct Body {
    parent: usize,
    /// parent body frame -> joint frame at q = 0.
    x_tree: Transform,
    axis: Vector3<f64>,
    /// `x_tree.rot^T axis`: the axis in the parent body's coordinates (prismatic joints).
    axis_in_parent: Vector3<f64>,
    /// 0: general axis; 1, 2, 3: +x, +y, +z; -1, -2, -3: -x, -y, -z.
    axis_kind: i8,
    prismatic: bool,
    inertia: RigidInertia,
    joint: usize,
}

impl Body {
    /// `S qd`: the joint's spatial velocity for rate `qd`.
    #[inline]
    fn subspace(&self, qd: f64) -> Motion {
        if self.prismatic {
            Motion::new(Vector3::zeros(), self.axis * qd)
        } else {
            Motion::new(self.axis * qd, Vector3::zeros())
        }
    }
    /// `Sᵀ f`.
    #[inline]
    fn s_dot(&self, f: &Force) -> f64 {
        if self.prismatic {
            self.axis.dot(&f.lin)
        } else {
            self.axis.dot(&f.ang)
        }
    }
    /// `S` as a 6-vector.
    #[inline]
    fn s6(&self) -> Vector6<f64> {
        let a = &self.axis;
        if self.prismatic {
            Vector6::new(0.0, 0.0, 0.0, a.x, a.y, a.z)
        } else {
            Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0)
        }
    }
}

#[derive(Clone, Debug)]
struct LoopData {
    spec: LoopClosure,
    body_a: usize,
    rot_a: Matrix3<f64>,
    pos_a: Vector3<f64>,
    body_b: usize,
    rot_b: Matrix3<f64>,
    pos_b: Vector3<f64>,
    /// Orientation pairs (vector on A, vector on B), in the frames' coordinates.
    pairs: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Which of the `3 + pairs.len()` rows are kept.
    active: Vec<bool>,
}

#[derive(Clone, Debug)]
struct ActuatorData {
    spec: Actuator,
    dof: usize,
    effort_limit: f64,
}

/// A fixed-base kinematic tree with optional loop closures and actuators. See the
/// [module docs](self).
#[derive(Clone, Debug)]
pub struct MultibodyTree {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    /// Links fixed to the world, in world coordinates (for the centre of mass and potential
    /// energy only).
    world_inertia: RigidInertia,
    gravity: Vector3<f64>,
    friction_velocity: f64,
    baumgarte: (f64, f64),
    loops: Vec<LoopData>,
    num_rows: usize,
    actuators: Vec<ActuatorData>,
    warnings: Vec<String>,
}

fn iso_parts(iso: &Isometry3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    (
        iso.rotation.to_rotation_matrix().into_inner(),
        iso.translation.vector,
    )
}

fn pose_to_iso(rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Isometry3<f64> {
    let r = nalgebra::Rotation3::from_matrix_unchecked(*rot);
    Isometry3::from_parts(
        Translation3::from(*pos),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// Checks an inertia tensor about the centre of mass: symmetric positive semi-definite with
/// principal moments obeying the triangle inequality (those of a physical body).
fn check_inertia(model: &str, link: &str, inertial: &Inertial) -> Result<()> {
    let m = inertial.mass;
    if !m.is_finite() || m < 0.0 {
        return Err(Error::invalid(
            model,
            format!("link '{link}' has mass {m}: a mass must be finite and non-negative"),
        ));
    }
    let i = &inertial.inertia;
    if i.iter().any(|x| !x.is_finite()) {
        return Err(Error::invalid(
            model,
            format!("link '{link}' has a non-finite inertia tensor"),
        ));
    }
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).abs().max() > 1e-12 * scale {
        return Err(Error::invalid(
            model,
            format!("link '{link}' has a non-symmetric inertia tensor"),
        ));
    }
    let eig = i.symmetric_eigenvalues();
    let tol = 1e-9 * scale;
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a < -tol || b < -tol || c < -tol {
        return Err(Error::invalid(
            model,
            format!(
                "link '{link}' has an inertia tensor that is not positive semi-definite \
                 (principal moments {a:.6e}, {b:.6e}, {c:.6e})"
            ),
        ));
    }
    if a + b < c - tol || b + c < a - tol || a + c < b - tol {
        return Err(Error::invalid(
            model,
            format!(
                "link '{link}' has principal moments of inertia {a:.6e}, {b:.6e}, {c:.6e} \
                 that violate the triangle inequality (no physical body has them)"
            ),
        ));
    }
    Ok(())
}

impl MultibodyTree {
    /// Builds a tree named `name` from links and joints.
    ///
    /// Errors (each naming the offending link or joint): duplicate link or joint names; a
    /// joint referencing a missing link; a joint whose child is its parent or the world; a
    /// link with two parents; a kinematic cycle (close loops with
    /// [`add_loop_closure`](Self::add_loop_closure) instead); several roots or none; a
    /// negative or non-finite mass, or an inertia that is not positive semi-definite or
    /// violates the triangle inequality; a moving body without mass properties; a zero axis;
    /// negative damping, friction or effort limit, or `lower > upper`.
    ///
    /// A link called `world` is the world frame; if no link is called so but a joint names
    /// `world` as its parent, the world link is added. Without a world link, the single root
    /// link is welded to the world at the origin (a fixed base).
    pub fn new(
        name: impl Into<String>,
        links: Vec<LinkSpec>,
        joints: Vec<JointSpec>,
    ) -> Result<Self> {
        let name = name.into();
        let err = |msg: String| Error::invalid(&name, msg);
        let mut links = links;
        if !links.iter().any(|l| l.name == "world")
            && joints
                .iter()
                .any(|j| j.parent == "world" || j.child == "world")
        {
            links.insert(
                0,
                LinkSpec {
                    name: "world".into(),
                    inertial: None,
                    visuals: Vec::new(),
                },
            );
        }
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(err(format!("link '{}' is declared twice", l.name)));
            }
        }
        let world = link_index.get("world").copied();
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        let mut jl: Vec<(usize, usize)> = Vec::with_capacity(joints.len());
        for (ji, j) in joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ji).is_some() {
                return Err(err(format!("joint '{}' is declared twice", j.name)));
            }
            let p = *link_index.get(j.parent.as_str()).ok_or_else(|| {
                err(format!(
                    "joint '{}' references the missing link '{}' as its parent",
                    j.name, j.parent
                ))
            })?;
            let c = *link_index.get(j.child.as_str()).ok_or_else(|| {
                err(format!(
                    "joint '{}' references the missing link '{}' as its child",
                    j.name, j.child
                ))
            })?;
            if p == c {
                return Err(err(format!(
                    "joint '{}' connects link '{}' to itself",
                    j.name, j.parent
                )));
            }
            if Some(c) == world {
                return Err(err(format!(
                    "joint '{}' has the world as its child",
                    j.name
                )));
            }
            if let Some(other) = parent_joint[c] {
                return Err(err(format!(
                    "link '{}' has two parents: it is the child of joints '{}' and '{}' \
                     (a kinematic loop must be closed by a loop joint, not a second parent)",
                    j.child, joints[other].name, j.name
                )));
            }
            parent_joint[c] = Some(ji);
            if j.joint_type != JointType::Fixed
                && (j.axis.iter().any(|x| !x.is_finite()) || j.axis.norm() <= 1e-12)
            {
                return Err(err(format!(
                    "joint '{}' has a zero or non-finite axis",
                    j.name
                )));
            }
            for (what, val) in [
                ("damping", j.damping),
                ("friction", j.friction),
                ("effort limit", j.limits.effort),
            ] {
                if val.is_nan() || val < 0.0 {
                    return Err(err(format!(
                        "joint '{}' has a negative {what} ({val})",
                        j.name
                    )));
                }
            }
            if !j.damping.is_finite() || !j.friction.is_finite() {
                return Err(err(format!(
                    "joint '{}' has non-finite damping or friction",
                    j.name
                )));
            }
            if j.limits.lower.is_nan() || j.limits.upper.is_nan() || j.limits.lower > j.limits.upper
            {
                return Err(err(format!(
                    "joint '{}' has position limits [{}, {}] that are not an interval",
                    j.name, j.limits.lower, j.limits.upper
                )));
            }
            jl.push((p, c));
        }
        // Roots.
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                // Every link has a parent: the joints form a cycle.
                return Err(cycle_error(&name, &links, &joints, &parent_joint, 0, true));
            }
            many => {
                let names: Vec<String> = many
                    .iter()
                    .map(|&i| format!("'{}'", links[i].name))
                    .collect();
                return Err(err(format!(
                    "no single root link: links {} are not the child of any joint (connect them \
                     to one tree rooted at one link or at 'world')",
                    names.join(", ")
                )));
            }
        };
        // Children lists in joint order; reachability.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
        for (ji, &(p, _)) in jl.iter().enumerate() {
            children[p].push(ji);
        }
        let mut reached = vec![false; links.len()];
        let mut order: Vec<usize> = Vec::with_capacity(joints.len()); // joints in DFS order
        let mut stack = vec![root];
        reached[root] = true;
        while let Some(l) = stack.pop() {
            for &ji in children[l].iter().rev() {
                let c = jl[ji].1;
                reached[c] = true;
                order.push(ji);
                stack.push(c);
            }
        }
        if let Some(start) = (0..links.len()).find(|&i| !reached[i]) {
            return Err(cycle_error(
                &name,
                &links,
                &joints,
                &parent_joint,
                start,
                false,
            ));
        }
        // Mass properties.
        for l in &links {
            if l.name == "world" {
                continue;
            }
            if let Some(inertial) = &l.inertial {
                check_inertia(&name, &l.name, inertial)?;
            }
        }
        // Link attachments (DFS order guarantees the parent is done first) and pending bodies.
        let nl = links.len();
        let mut body_of: Vec<usize> = vec![NONE; nl];
        let mut pose_rot: Vec<Matrix3<f64>> = vec![Matrix3::identity(); nl];
        let mut pose_pos: Vec<Vector3<f64>> = vec![Vector3::zeros(); nl];
        // pending body k: (joint index, parent pending body, x_tree pose (rot, pos))
        let mut pending: Vec<(usize, usize, Matrix3<f64>, Vector3<f64>)> = Vec::new();
        for &ji in &order {
            let (p, c) = jl[ji];
            let (ro, po) = iso_parts(&joints[ji].origin);
            let rot = pose_rot[p] * ro;
            let pos = pose_pos[p] + pose_rot[p] * po;
            if joints[ji].joint_type == JointType::Fixed {
                body_of[c] = body_of[p];
                pose_rot[c] = rot;
                pose_pos[c] = pos;
            } else {
                body_of[c] = pending.len();
                pending.push((ji, body_of[p], rot, pos));
            }
        }
        // Body numbering: joint declaration order, parents first (stable topological sort).
        let np = pending.len();
        let mut placed = vec![NONE; np]; // pending -> final index
        let mut sequence: Vec<usize> = Vec::with_capacity(np);
        while sequence.len() < np {
            let next = (0..np)
                .filter(|&k| {
                    placed[k] == NONE && (pending[k].1 == NONE || placed[pending[k].1] != NONE)
                })
                .min_by_key(|&k| pending[k].0)
                .expect("a tree always has a placeable body");
            placed[next] = sequence.len();
            sequence.push(next);
        }
        let mut bodies: Vec<Body> = Vec::with_capacity(np);
        for &k in &sequence {
            let (ji, parent, rot, pos) = pending[k];
            let x_tree = Transform::from_pose(&rot, &pos);
            let axis = joints[ji].axis.normalize();
            bodies.push(Body {
                parent: if parent == NONE { NONE } else { placed[parent] },
                x_tree,
                axis,
                axis_in_parent: x_tree.rot.tr_mul(&axis),
                axis_kind: axis_kind(&axis),
                prismatic: joints[ji].joint_type == JointType::Prismatic,
                inertia: RigidInertia::ZERO,
                joint: ji,
            });
        }
        for b in body_of.iter_mut() {
            if *b != NONE {
                *b = placed[*b];
            }
        }
        // Lump inertias.
        let mut world_inertia = RigidInertia::ZERO;
        let mut has_inertial = vec![false; np];
        for (li, l) in links.iter().enumerate() {
            if Some(li) == world {
                continue;
            }
            let Some(inertial) = &l.inertial else {
                continue;
            };
            let (rc, pc) = iso_parts(&inertial.origin);
            let i_link = RigidInertia::from_com(
                inertial.mass,
                &pc,
                &(rc * inertial.inertia * rc.transpose()),
            );
            // link_X_body, to re-express in the body frame.
            let x = Transform::from_pose(&pose_rot[li], &pose_pos[li]);
            let i_body = i_link.transform_to_parent(&x);
            if body_of[li] == NONE {
                world_inertia += i_body;
            } else {
                bodies[body_of[li]].inertia += i_body;
                has_inertial[body_of[li]] = true;
            }
        }
        for (b, body) in bodies.iter().enumerate() {
            if !has_inertial[b] {
                let j = &joints[body.joint];
                return Err(err(format!(
                    "link '{}' (child of {} joint '{}') has no <inertial>: a link that moves \
                     needs mass properties (on it or on a link welded to it)",
                    j.child,
                    j.joint_type.as_str(),
                    j.name
                )));
            }
        }
        let mut dof_of_joint = vec![None; joints.len()];
        for (b, body) in bodies.iter().enumerate() {
            dof_of_joint[body.joint] = Some(b);
        }
        let out_joints: Vec<Joint> = joints
            .into_iter()
            .enumerate()
            .map(|(ji, j)| Joint {
                dof: dof_of_joint[ji],
                axis: if j.joint_type == JointType::Fixed {
                    j.axis
                } else {
                    j.axis.normalize()
                },
                parent_link: jl[ji].0,
                child_link: jl[ji].1,
                name: j.name,
                joint_type: j.joint_type,
                origin: j.origin,
                limits: if j.joint_type == JointType::Continuous {
                    JointLimits {
                        lower: f64::NEG_INFINITY,
                        upper: f64::INFINITY,
                        ..j.limits
                    }
                } else {
                    j.limits
                },
                damping: j.damping,
                friction: j.friction,
            })
            .collect();
        let out_links: Vec<Link> = links
            .into_iter()
            .enumerate()
            .map(|(li, l)| Link {
                parent_joint: parent_joint[li],
                body: if body_of[li] == NONE {
                    None
                } else {
                    Some(body_of[li])
                },
                pose_in_body: pose_to_iso(&pose_rot[li], &pose_pos[li]),
                name: l.name,
                inertial: l.inertial,
                visuals: l.visuals,
            })
            .collect();
        Ok(MultibodyTree {
            name,
            links: out_links,
            joints: out_joints,
            bodies,
            world_inertia,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            friction_velocity: 0.01,
            baumgarte: (0.0, 0.0),
            loops: Vec::new(),
            num_rows: 0,
            actuators: Vec::new(),
            warnings: Vec::new(),
        })
    }

    // ----------------------------------------------------------------------------------
    // Description.

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of degrees of freedom `n` (= size of `q` and of `v`).
    pub fn num_dofs(&self) -> usize {
        self.bodies.len()
    }

    /// All links, in the order given (an implicit `world` link first, if one was added).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints (fixed ones included), in the order given.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The joint of degree of freedom `dof` (`dof < num_dofs()`).
    pub fn dof_joint(&self, dof: usize) -> &Joint {
        &self.joints[self.bodies[dof].joint]
    }

    /// The index into `q` of the degree of freedom of the joint called `name` (`None` for an
    /// unknown or fixed joint).
    pub fn dof_index(&self, joint: &str) -> Option<usize> {
        self.joints
            .iter()
            .find(|j| j.name == joint)
            .and_then(|j| j.dof)
    }

    /// The names of the `n` degrees of freedom (their joints' names), in `q` order.
    pub fn dof_names(&self) -> Vec<String> {
        (0..self.num_dofs())
            .map(|i| self.dof_joint(i).name.clone())
            .collect()
    }

    /// The parent degree of freedom of each degree of freedom (`None` for those whose joint
    /// hangs from the world). Parents come first: `parent[i] < i`.
    pub fn dof_parents(&self) -> Vec<Option<usize>> {
        self.bodies
            .iter()
            .map(|b| {
                if b.parent == NONE {
                    None
                } else {
                    Some(b.parent)
                }
            })
            .collect()
    }

    /// Gravity, the acceleration of free fall in world coordinates (m/s²); `[0, 0, -9.81]` by
    /// default.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Sets gravity (m/s², world coordinates).
    pub fn set_gravity(&mut self, g: Vector3<f64>) {
        self.gravity = g;
    }

    /// The velocity scale `v_s > 0` (rad/s or m/s) of the smooth Coulomb friction model
    /// `-f tanh(v / v_s)`; 0.01 by default.
    pub fn friction_velocity(&self) -> f64 {
        self.friction_velocity
    }

    /// Sets the friction velocity scale; errors unless `v_s` is finite and positive.
    pub fn set_friction_velocity(&mut self, v_s: f64) -> Result<()> {
        if !(v_s > 0.0 && v_s.is_finite()) {
            return Err(Error::invalid(
                &self.name,
                format!("the friction velocity must be positive and finite, got {v_s}"),
            ));
        }
        self.friction_velocity = v_s;
        Ok(())
    }

    /// Sets the viscous damping `b >= 0` (N m s/rad or N s/m) of degree of freedom `dof`.
    pub fn set_damping(&mut self, dof: usize, b: f64) -> Result<()> {
        if dof >= self.num_dofs() || !(b >= 0.0 && b.is_finite()) {
            return Err(Error::invalid(
                &self.name,
                format!("cannot set damping {b} of degree of freedom {dof}"),
            ));
        }
        let j = self.bodies[dof].joint;
        self.joints[j].damping = b;
        Ok(())
    }

    /// Warnings collected while reading a description (e.g. skipped transmissions).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    pub(crate) fn push_warning(&mut self, w: String) {
        self.warnings.push(w);
    }

    /// Total mass (kg) of all links except the world, those welded to it included.
    pub fn total_mass(&self) -> f64 {
        self.world_inertia.mass + self.bodies.iter().map(|b| b.inertia.mass).sum::<f64>()
    }

    /// A workspace for this tree's algorithms (allocates; do it once).
    pub fn workspace(&self) -> Workspace {
        Workspace::new(self.num_dofs(), self.num_rows)
    }

    fn check_len(&self, what: &str, got: usize, expected: usize) -> Result<()> {
        if got != expected {
            return Err(Error::WrongSize {
                system: self.name.clone(),
                what: what.into(),
                expected,
                got,
            });
        }
        Ok(())
    }
}

fn cycle_error(
    model: &str,
    links: &[LinkSpec],
    joints: &[JointSpec],
    parent_joint: &[Option<usize>],
    start: usize,
    no_root: bool,
) -> Error {
    // Follow parents from `start` until a link repeats: that is the cycle.
    let index: HashMap<&str, usize> = links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut seen = vec![usize::MAX; links.len()];
    let mut path = Vec::new();
    let mut l = start;
    while seen[l] == usize::MAX {
        seen[l] = path.len();
        path.push(l);
        match parent_joint[l] {
            Some(j) => l = index[joints[j].parent.as_str()],
            None => break,
        }
    }
    let cycle: Vec<usize> = if seen[l] != usize::MAX {
        path[seen[l]..].to_vec()
    } else {
        path
    };
    let joint_names: Vec<String> = cycle
        .iter()
        .rev()
        .filter_map(|&l| parent_joint[l].map(|j| format!("'{}'", joints[j].name)))
        .collect();
    let link_names: Vec<String> = cycle
        .iter()
        .rev()
        .map(|&l| format!("'{}'", links[l].name))
        .collect();
    Error::invalid(
        model,
        format!(
            "{}kinematic cycle without a declared loop joint: joints {} connect links {} in a \
             closed loop (no link of it is connected to the root); declare one of these \
             joints as a <loop_joint> instead",
            if no_root {
                "no root link (every link is the child of a joint): "
            } else {
                ""
            },
            joint_names.join(", "),
            link_names.join(", ")
        ),
    )
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn trees_and_workspaces_are_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<MultibodyTree>();
        check::<Workspace>();
        check::<crate::multibody::RigidBodyPlant>();
    }
}
