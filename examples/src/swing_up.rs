//! The acrobot swung up by energy shaping (Spong 1994, as in Drake's
//! `examples/acrobot/spong_controller.h`) with a hybrid switch to LQR near upright.
//!
//! The controller is a [`HybridSystem`] of two modes over the plant's state
//! `[shoulder, elbow, shoulder_dot, elbow_dot]`:
//!
//! - `swing_up` ([`SpongSwingUp`]): collocated partial feedback linearization of the elbow
//!   (the actuated joint) to a PD law on its angle, plus the energy-pumping torque
//!   `-k_e (E - E_up) elbow_dot`, which makes the total energy `E` converge to the upright's
//!   (`dE/dt = elbow_dot u` less the damping);
//! - `balance`: the upright LQR `u = -K (x - x_up)` on the state with its angles wrapped
//!   to within `pi` of the upright ([`AngleWrap`] before a
//!   [`StateFeedback`](drake_core::controllers::StateFeedback)).
//!
//! The transition fires when the LQR's cost-to-go `(x - x_up)ᵀ S (x - x_up)` (angles
//! wrapped) falls below a threshold (Drake's `1e3`) near upright, located as a zero crossing.

use std::f64::consts::PI;

use drake_core::combinations::{cascade, feedback, Diagram, DiagramBuilder};
use drake_core::controllers::{lqr_at, Lqr, LqrOptions};
use drake_core::hybrid::{Guard, HybridSystem, Jump};
use drake_core::multibody::RigidBodyPlant;
use drake_core::primitives::lti::LinearSystem;
use drake_core::primitives::{Saturated, WithInputLimits};
use drake_core::{simulate, Error, Frame, Result, Simulation, SimulationOptions, System};
use nalgebra::{DMatrix, DVector};

/// `a` wrapped into `[c - pi, c + pi)`.
pub fn wrap_to(a: f64, c: f64) -> f64 {
    c + (a - c + PI).rem_euclid(2.0 * PI) - PI
}

/// A static system that passes its input through with the chosen coordinates (angles)
/// wrapped into `[c - pi, c + pi)` about their centres `c`.
#[derive(Clone, Debug)]
pub struct AngleWrap {
    name: String,
    frame: Frame,
    centres: Vec<Option<f64>>,
}

impl AngleWrap {
    /// Passes `frame`'s coordinates through; coordinate `i` is wrapped about `centres[i]`
    /// when that is `Some`. Errors: `centres` of another length than the frame.
    pub fn new(name: impl Into<String>, frame: Frame, centres: Vec<Option<f64>>) -> Result<Self> {
        let name = name.into();
        if centres.len() != frame.dim() {
            return Err(Error::WrongSize {
                system: name,
                what: "angle centres".into(),
                expected: frame.dim(),
                got: centres.len(),
            });
        }
        Ok(AngleWrap {
            name,
            frame,
            centres,
        })
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        for ((yi, &xi), c) in y.iter_mut().zip(x).zip(&self.centres) {
            *yi = c.map_or(xi, |c| wrap_to(xi, c));
        }
    }
}

impl System for AngleWrap {
    fn name(&self) -> &str {
        &self.name
    }
    fn num_continuous_states(&self) -> usize {
        0
    }
    fn num_inputs(&self) -> usize {
        self.centres.len()
    }
    fn num_outputs(&self) -> usize {
        self.centres.len()
    }
    fn feedthrough(&self, output: usize, input: usize) -> bool {
        output == input
    }
    fn input_frame(&self) -> Frame {
        self.frame.clone()
    }
    fn output_frame(&self) -> Frame {
        self.frame.clone()
    }
    fn dynamics(&self, _t: f64, _x: &[f64], _u: &[f64], _xcdot: &mut [f64]) -> Result<()> {
        Ok(())
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) -> Result<()> {
        self.apply(u, y);
        Ok(())
    }
}

/// Gains of [`SpongSwingUp`] (Drake's defaults: `k_e = 5`, `k_p = 50`, `k_d = 5`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpongGains {
    /// Energy-pumping gain (1/(J s)).
    pub k_e: f64,
    /// Proportional gain on the elbow angle (1/s²).
    pub k_p: f64,
    /// Derivative gain on the elbow rate (1/s).
    pub k_d: f64,
}

impl Default for SpongGains {
    fn default() -> Self {
        SpongGains {
            k_e: 5.0,
            k_p: 50.0,
            k_d: 5.0,
        }
    }
}

/// Spong's energy-shaping swing-up law for a two-joint plant whose second joint is the only
/// actuated one (the acrobot), as a static [`System`] from the plant's state to its input:
///
/// `u = (v - a(x)) / b(x) - k_e (E(x) - E_up) q2_dot`, `v = -k_p wrap(q2) - k_d q2_dot`,
///
/// where `q2_ddot = a(x) + b(x) u` (the plant's own forward dynamics, affine in `u`: `a` at
/// `u = 0`, `b` the difference to `u = 1`), so the first term makes the elbow follow
/// `q2_ddot = v` (collocated partial feedback linearization), and `E_up` is the plant's
/// energy at rest upright.
#[derive(Clone, Debug)]
pub struct SpongSwingUp {
    name: String,
    plant: RigidBodyPlant,
    gains: SpongGains,
    e_up: f64,
}

impl SpongSwingUp {
    /// The law for `plant` (two joints, one actuator on the second, state output) with the
    /// upright at `x_up`. Errors: another plant shape.
    pub fn new(plant: RigidBodyPlant, x_up: &[f64], gains: SpongGains) -> Result<Self> {
        let name = format!("{}_swing_up", plant.name());
        if plant.num_dofs() != 2 || plant.num_inputs() != 1 || plant.num_outputs() != 4 {
            return Err(Error::Unsupported {
                system: name,
                message: format!(
                    "Spong's swing-up needs two joints, one actuator and the state as output \
                     (got {} joints, {} inputs, {} outputs)",
                    plant.num_dofs(),
                    plant.num_inputs(),
                    plant.num_outputs()
                ),
            });
        }
        let e_up = plant.energy(x_up)?;
        Ok(SpongSwingUp {
            name,
            plant,
            gains,
            e_up,
        })
    }

    /// The energy error `E(x) - E_up` (J).
    pub fn energy_error(&self, x: &[f64]) -> Result<f64> {
        Ok(self.plant.energy(x)? - self.e_up)
    }
}

impl System for SpongSwingUp {
    fn name(&self) -> &str {
        &self.name
    }
    fn num_continuous_states(&self) -> usize {
        0
    }
    fn num_inputs(&self) -> usize {
        4
    }
    fn num_outputs(&self) -> usize {
        1
    }
    fn input_frame(&self) -> Frame {
        self.plant.output_frame()
    }
    fn output_frame(&self) -> Frame {
        self.plant.input_frame()
    }
    fn dynamics(&self, _t: f64, _x: &[f64], _u: &[f64], _xcdot: &mut [f64]) -> Result<()> {
        Ok(())
    }
    fn output(&self, t: f64, _x: &[f64], x: &[f64], u: &mut [f64]) -> Result<()> {
        let mut f0 = [0.0; 4];
        let mut f1 = [0.0; 4];
        self.plant.dynamics(t, x, &[0.0], &mut f0)?;
        self.plant.dynamics(t, x, &[1.0], &mut f1)?;
        let (a, b) = (f0[3], f1[3] - f0[3]);
        let g = &self.gains;
        let v = -g.k_p * wrap_to(x[1], 0.0) - g.k_d * x[3];
        u[0] = (v - a) / b - g.k_e * self.energy_error(x)? * x[3];
        Ok(())
    }
}

/// The acrobot's upright `[pi, 0, 0, 0]` (the shoulder's `0` hangs down).
pub const ACROBOT_UPRIGHT: [f64; 4] = [PI, 0.0, 0.0, 0.0];

/// The LQR cost-to-go `dxᵀ S dx` of `x` about `x_up` with the two angles wrapped.
fn cost_to_go(s: &DMatrix<f64>, x_up: &[f64], x: &[f64]) -> f64 {
    let dx = DVector::from_iterator(
        4,
        (0..4).map(|i| {
            let d = x[i] - x_up[i];
            if i < 2 {
                wrap_to(d, 0.0)
            } else {
                d
            }
        }),
    );
    (dx.transpose() * s * &dx)[(0, 0)]
}

/// The largest angle error (rad, each joint, wrapped) at which [`spong_controller`] hands
/// over to the LQR.
pub const SWITCH_ANGLE: f64 = 0.5;

/// The swing-up-and-balance controller of `plant` (see the module's docs): mode 0
/// `swing_up`, mode 1 `balance`, switching once when the cost-to-go of `lqr` falls below
/// `threshold` with both angles within [`SWITCH_ANGLE`] of upright. (The cost alone, Drake's
/// rule, also admits fast states far from upright along the weak directions of `S`, where the
/// linearization does not hold: the LQR then catches the acrobot only after tumbling.)
pub fn spong_controller(
    plant: &RigidBodyPlant,
    lqr: &Lqr,
    gains: SpongGains,
    threshold: f64,
) -> Result<HybridSystem> {
    let x_up = lqr.x0.clone();
    let swing = SpongSwingUp::new(plant.clone(), &x_up, gains)?;
    let centres = vec![Some(x_up[0]), Some(x_up[1]), None, None];
    let wrap = AngleWrap::new("wrap", plant.output_frame(), centres)?;
    let balance = cascade(wrap, lqr.controller_for(plant)?)?;
    let mut h = HybridSystem::new(format!("{}_spong", plant.name()));
    let m_swing = h.add_mode("swing_up", Box::new(swing))?;
    let m_balance = h.add_mode("balance", Box::new(balance))?;
    let s = lqr.s.clone();
    let up = x_up.clone();
    let near = Guard::new(move |_t, _x, u| {
        let d1 = wrap_to(u[0] - up[0], 0.0).abs();
        let d2 = wrap_to(u[1] - up[1], 0.0).abs();
        d1.max(d2) - SWITCH_ANGLE
    })
    .labeled(format!("both angles within {SWITCH_ANGLE} rad of upright"));
    let guard = Guard::new(move |_t, _x, u| cost_to_go(&s, &x_up, u) - threshold)
        .labeled(format!("LQR cost-to-go below {threshold}"))
        .and(near);
    h.add_transition("to_balance", m_swing, guard, move |_t, _x, _u| {
        Ok(Jump::to(m_balance, vec![]))
    })?;
    h.set_input_frame(plant.output_frame())?;
    h.set_output_frame(plant.input_frame())?;
    Ok(h)
}

/// The elbow's torque limit of the swing-up (N m), as in Drake's acrobot example.
pub const ACROBOT_TORQUE_LIMIT: f64 = 20.0;

/// The acrobot of examples/urdf/Acrobot.urdf.
pub fn acrobot_plant() -> Result<RigidBodyPlant> {
    RigidBodyPlant::from_urdf_str(include_str!("../urdf/Acrobot.urdf"))
}

/// The upright LQR of the swing-up's balance mode: `Q = diag(10, 10, 1, 1)`, `R = 1` (as in
/// Drake's acrobot example).
pub fn acrobot_upright_lqr(plant: &RigidBodyPlant) -> Result<Lqr> {
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![10.0, 10.0, 1.0, 1.0]));
    let r = DMatrix::from_element(1, 1, 1.0);
    lqr_at(
        plant,
        &ACROBOT_UPRIGHT,
        None,
        &q,
        &r,
        &LqrOptions::default(),
    )
}

/// The swing-up controller of the acrobot as one system, for export as an FMU (the runtime's
/// `AcrobotSwingUp` example): [`spong_controller`] (Drake's gains, [`acrobot_upright_lqr`],
/// switch at cost-to-go `1e3`) followed by the elbow's torque limit
/// ([`ACROBOT_TORQUE_LIMIT`], saturation with located switches). Input: the acrobot's state
/// under its output names (`shoulder`, `elbow`, `shoulder_dot`, `elbow_dot`); output: its
/// input (`elbow_torque`), so `drake compose feedback Acrobot.fmu AcrobotSwingUp.fmu`
/// pairs them by name.
pub fn acrobot_swing_up_controller() -> Result<Diagram> {
    let plant = acrobot_plant()?;
    let up = acrobot_upright_lqr(&plant)?;
    let c = spong_controller(&plant, &up, SpongGains::default(), 1e3)?;
    let u = plant.input_frame();
    let limit = Saturated::new(
        LinearSystem::gain("torque_limit", DMatrix::identity(1, 1))?.with_frames(
            u.clone(),
            Frame::empty(),
            u,
        )?,
        vec![-ACROBOT_TORQUE_LIMIT],
        vec![ACROBOT_TORQUE_LIMIT],
    )?;
    let mut d = DiagramBuilder::new("AcrobotSwingUp");
    let ic = d.add("spong", c)?;
    let il = d.add("torque_limit", limit)?;
    d.connect(ic, il)?;
    d.expose_input(ic)?;
    d.expose_output(il)?;
    d.build()
}

/// The acrobot (examples/urdf/Acrobot.urdf) with its elbow torque saturated at
/// [`ACROBOT_TORQUE_LIMIT`] swung up from `x0` by [`spong_controller`] (Drake's gains, LQR
/// `Q = diag(10, 10, 1, 1)`, `R = 1`, switch at cost-to-go `1e3`) for `duration` s. State:
/// `[actuator saturation mode, controller mode, shoulder, elbow, shoulder_dot, elbow_dot]`.
pub fn acrobot_swing_up(x0: &[f64], duration: f64) -> Result<Simulation> {
    let plant = acrobot_plant()?;
    let up = acrobot_upright_lqr(&plant)?;
    let c = spong_controller(&plant, &up, SpongGains::default(), 1e3)?;
    let limited =
        plant.with_input_limits(vec![-ACROBOT_TORQUE_LIMIT], vec![ACROBOT_TORQUE_LIMIT])?;
    let closed = feedback(limited, c)?;
    // The default start (modes: within limits, swinging up), then the plant's state.
    let mut start = vec![0.0; closed.num_states()];
    closed.initial_state(0.0, &vec![0.0; closed.num_inputs()], &mut start);
    let n = start.len();
    start[n - 4..].copy_from_slice(x0);
    simulate(
        &closed,
        (0.0, duration),
        Some(&start),
        &SimulationOptions::with_tolerance(1e-9),
    )
    .map_err(|e| e.error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn wrapping_lands_within_pi_of_the_centre() {
        assert!((wrap_to(3.0 * PI + 0.1, PI) - (PI + 0.1)).abs() < 1e-12);
        assert!((wrap_to(-PI + 0.1, PI) - (PI + 0.1)).abs() < 1e-12);
        assert!((wrap_to(-0.2, 0.0) + 0.2).abs() < 1e-15);
    }

    /// From hanging nearly at rest, the energy shaping pumps the acrobot up within the torque
    /// limit, the guard hands over to the LQR once near upright, and the LQR catches it
    /// without tumbling: after the switch the controller stays in `balance` and neither link
    /// gets as far as horizontal from its upright (both wrapped angle errors below pi/2), and
    /// at the end the state is upright at rest to 1e-6.
    #[test]
    fn the_acrobot_swings_up_and_stays_upright() {
        let sim = acrobot_swing_up(&[0.1, 0.0, 0.0, 0.0], 20.0).unwrap();
        let rows = sim.state.rows();

        let switch = rows
            .iter()
            .position(|(_, x)| x[1] == 1.0)
            .expect("the controller switched to balancing");
        let t_switch = rows[switch].0;
        assert!(t_switch > 1.0 && t_switch < 15.0, "switched at {t_switch}");
        for (t, x) in &rows[switch..] {
            assert_eq!(x[1], 1.0, "stays in balance at {t}");
            let (d1, d2) = (wrap_to(x[2], PI) - PI, wrap_to(x[3], 0.0));
            assert!(d1.abs() < FRAC_PI_2 && d2.abs() < FRAC_PI_2, "{t}: {x:?}");
        }
        let x = &sim.final_state;
        let (d1, d2) = (wrap_to(x[2], PI) - PI, wrap_to(x[3], 0.0));
        assert!(d1.abs() < 1e-6 && d2.abs() < 1e-6, "{x:?}");
        assert!(x[4].abs() < 1e-6 && x[5].abs() < 1e-6, "{x:?}");
    }
}
