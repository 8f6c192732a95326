//! [`HybridSystem`]: modes, guarded transitions and the state layout that keeps the active
//! mode in `x`.

use super::guard::Guard;
use crate::error::{Error, Result};
use crate::framework::SystemKind;
use crate::framework::{EventOutcome, Frame, InputLimits, Parameter, SampleTime, System};

/// Transition status: go on simulating.
pub const STATUS_CONTINUE: i32 = 0;
/// Transition status: stop the simulation at this instant (the manual's status 1).
pub const STATUS_STOP: i32 = 1;

/// What a transition function `x+ = Delta(t, x-, u)` returns: the new state of the
/// destination mode, the destination mode and a status.
#[derive(Clone, Debug, PartialEq)]
pub struct Jump {
    /// The destination mode's new state (that mode's own `[x_d; x_c]`, of exactly its
    /// `num_states()` elements).
    pub state: Vec<f64>,
    /// Index of the destination mode (as returned by [`HybridSystem::add_mode`]).
    pub mode: usize,
    /// [`STATUS_CONTINUE`] (0) or [`STATUS_STOP`] (1); any other value is a
    /// [`Error::BadTransition`].
    pub status: i32,
}

impl Jump {
    /// A jump to `mode` with `state` that lets the simulation go on (status 0).
    pub fn to(mode: usize, state: Vec<f64>) -> Jump {
        Jump {
            state,
            mode,
            status: STATUS_CONTINUE,
        }
    }

    /// A jump to `mode` with `state` after which the simulation stops (status 1).
    pub fn stop_at(mode: usize, state: Vec<f64>) -> Jump {
        Jump {
            state,
            mode,
            status: STATUS_STOP,
        }
    }

    /// The same jump with another status.
    pub fn with_status(mut self, status: i32) -> Jump {
        self.status = status;
        self
    }
}

type JumpFn = dyn Fn(f64, &[f64], &[f64]) -> Result<Jump>;

struct Mode {
    name: String,
    sys: Box<dyn System>,
    nd: usize,
    nc: usize,
    nz: usize,
    /// Index of this mode's first zero crossing in the hybrid system's list.
    zc_offset: usize,
    /// For each of the mode's sample times, its index in the hybrid system's union.
    rate_map: Vec<usize>,
}

struct Transition {
    name: String,
    from: usize,
    guard: Guard,
    jump: Box<JumpFn>,
}

/// A hybrid system: a set of modes (each a [`System`]: continuous, discrete or mixed) and
/// guarded transitions between them, after Drake's `HybridDrakeSystem`.
///
/// # Building
/// Start from [`HybridSystem::new`] (no modes), add modes with [`add_mode`](Self::add_mode)
/// and transitions with [`add_transition`](Self::add_transition). All modes share the number
/// of inputs and of outputs (the first mode's input and output frames are the hybrid
/// system's unless set with [`set_input_frame`](Self::set_input_frame) /
/// [`set_output_frame`](Self::set_output_frame)). Modes with state constraints are refused.
///
/// # State
/// `x = [mode; x_d slots; x_c slots]`. `x[0]` is the index of the active mode, a discrete
/// state holding an integer (an FMU Integer when exported); it changes only at transitions.
/// The active mode's own state `[x_d_m; x_c_m]` sits in the first `nd_m` discrete slots and
/// the first `nc_m` continuous slots; every unused slot is zero. The hybrid system has
/// `1 + max_m nd_m` discrete and `max_m nc_m` continuous states, so its size is
/// `1 + max_m n_m` whenever the modes are of one kind (all continuous, say) and
/// `1 + max nd_m + max nc_m` in general (the continuous/discrete split of a [`System`] is
/// fixed, so discrete and continuous slots cannot be shared). Slot names in the state frame
/// are the modes' coordinate names where the modes using a slot agree, `xd[i]` / `xc[i]`
/// otherwise (see [`set_state_frame`](Self::set_state_frame) to choose them).
///
/// # Dynamics, output, updates
/// `dynamics`, `output` and `update` are those of the active mode (the unused derivative
/// slots are zero). The sample times are the union of the modes' sample times; at a hit only
/// the active mode updates, and only if one of its own rates hit.
///
/// # Events
/// Zero crossings: first one per transition, in the order they were added (transition `j`
/// is zero crossing `j`), then each mode's own zero crossings (mode by mode). The guard of a
/// transition whose source mode is not active, and every zero crossing of an inactive mode,
/// reads `+1` and so never fires. When events fire at one instant:
///
/// 1. the active mode's own zero crossings that fired go to its
///    [`handle_event`](System::handle_event) (which may change its state);
/// 2. then, if guards fired, **the transition with the lowest index fires** (one per event
///    pass), with the state the mode's handler left: its jump replaces the mode and the state,
///    status 1 stops the simulation;
/// 3. if a guard of the new mode already holds (`phi <= 0`) the handler asks the simulator to
///    iterate ([`EventOutcome::iterate`]), so chained instantaneous transitions (A to B to C
///    at one instant) work. A guard that never leaves the triggered region makes the
///    simulator stop with [`Error::Chattering`] after
///    [`max_event_iterations`](crate::SimulationOptions::max_event_iterations) passes
///    (the error lists the zero-crossing indices, i.e. the transition indices; see
///    [`zero_crossing_description`](Self::zero_crossing_description)), and Zeno
///    accumulation (events ever closer in time) is reported by the simulator's Zeno
///    detection unless a transition stops the run by status first (as the bouncing ball
///    does).
///
/// A transition that names a mode that does not exist, returns a state whose size does not
/// fit the destination mode, or returns a status other than 0 or 1 is an
/// [`Error::BadTransition`] naming the hybrid system, the modes and the transition; the
/// simulator returns it with the trajectory up to that instant.
///
/// # Parameters
/// The modes' parameters, named `<mode name>.<parameter name>`, mode by mode.
///
/// ```
/// use drake_core::hybrid::{Guard, HybridSystem, Jump};
/// use drake_core::{simulate, SimulationOptions, System, Result};
///
/// /// xdot = rate (a one-state integrator).
/// struct Ramp(f64);
/// impl System for Ramp {
///     fn name(&self) -> &str { "ramp" }
///     fn num_continuous_states(&self) -> usize { 1 }
///     fn num_inputs(&self) -> usize { 0 }
///     fn num_outputs(&self) -> usize { 1 }
///     fn dynamics(&self, _: f64, _: &[f64], _: &[f64], xdot: &mut [f64]) -> Result<()> {
///         xdot[0] = self.0;
///         Ok(())
///     }
///     fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64]) -> Result<()> {
///         y[0] = x[0];
///         Ok(())
///     }
/// }
///
/// // A thermostat-like sawtooth: rise at 1 until x = 1, then fall at 2 until x = 0.
/// let mut h = HybridSystem::new("sawtooth");
/// let up = h.add_mode("up", Box::new(Ramp(1.0))).unwrap();
/// let down = h.add_mode("down", Box::new(Ramp(-2.0))).unwrap();
/// h.add_transition("top", up, Guard::state_above(0, 1.0), move |_, x, _| Ok(Jump::to(down, x.to_vec())))
///     .unwrap();
/// h.add_transition("bottom", down, Guard::state_below(0, 0.0), move |_, x, _| Ok(Jump::to(up, x.to_vec())))
///     .unwrap();
/// let sim = simulate(&h, (0.0, 2.0), Some(&[0.0, 0.0]), &SimulationOptions::with_tolerance(1e-10)).unwrap();
/// // Up over [0, 1], down over [1, 1.5], up again: at t = 2, x = 0.5 in mode "up".
/// assert_eq!(sim.final_state[0], 0.0);
/// assert!((sim.final_state[1] - 0.5).abs() < 1e-9);
/// ```
pub struct HybridSystem {
    name: String,
    modes: Vec<Mode>,
    transitions: Vec<Transition>,
    /// Transition indices out of each mode, ascending.
    outgoing: Vec<Vec<usize>>,
    initial_mode: usize,
    nd: usize,
    nc: usize,
    nz: usize,
    rates: Vec<SampleTime>,
    time_invariant_transitions: bool,
    input_frame: Option<Frame>,
    output_frame: Option<Frame>,
    state_frame: Option<Frame>,
}

/// Mode states up to this size are gathered on the stack.
const STACK: usize = 32;

impl HybridSystem {
    /// An empty hybrid system called `name` (no modes, no transitions).
    pub fn new(name: impl Into<String>) -> Self {
        HybridSystem {
            name: name.into(),
            modes: Vec::new(),
            transitions: Vec::new(),
            outgoing: Vec::new(),
            initial_mode: 0,
            nd: 0,
            nc: 0,
            nz: 0,
            rates: Vec::new(),
            time_invariant_transitions: false,
            input_frame: None,
            output_frame: None,
            state_frame: None,
        }
    }

    /// Adds a mode called `name` and returns its index (0, 1, ... in the order added).
    ///
    /// Errors: a name that is empty or already used ([`Error::InvalidArgument`]); a number of
    /// inputs or outputs that differs from the first mode's ([`Error::WrongSize`]); a mode
    /// with state constraints ([`Error::Unsupported`]).
    pub fn add_mode(&mut self, name: impl Into<String>, sys: Box<dyn System>) -> Result<usize> {
        let name = name.into();
        if name.is_empty() || self.modes.iter().any(|m| m.name == name) {
            return Err(Error::invalid(
                &self.name,
                format!("mode name '{name}' is empty or already used"),
            ));
        }
        if let Some(first) = self.modes.first() {
            for (what, expected, got) in [
                ("inputs", first.sys.num_inputs(), sys.num_inputs()),
                ("outputs", first.sys.num_outputs(), sys.num_outputs()),
            ] {
                if expected != got {
                    return Err(Error::WrongSize {
                        system: self.name.clone(),
                        what: format!(
                            "number of {what} of mode '{name}' (system '{}'; mode '{}' has {expected})",
                            sys.name(),
                            first.name
                        ),
                        expected,
                        got,
                    });
                }
            }
        }
        if sys.num_constraints() > 0 {
            return Err(Error::Unsupported {
                system: self.name.clone(),
                message: format!(
                    "mode '{name}' (system '{}') has state constraints, which hybrid modes do not support",
                    sys.name()
                ),
            });
        }
        let (nd, nc, nz) = (
            sys.num_discrete_states(),
            sys.num_continuous_states(),
            sys.num_zero_crossings(),
        );
        if nd + nc != sys.num_states() {
            return Err(Error::invalid(
                &self.name,
                format!("mode '{name}': num_states() is not num_discrete_states() + num_continuous_states()"),
            ));
        }
        self.modes.push(Mode {
            name,
            sys,
            nd,
            nc,
            nz,
            zc_offset: 0,
            rate_map: Vec::new(),
        });
        self.rebuild();
        Ok(self.modes.len() - 1)
    }

    /// Adds a transition called `name` out of mode `from`: when `guard` goes from `> 0` to
    /// `<= 0` while `from` is active, `jump(t, x_from, u)` gives the destination mode, its new
    /// state and a status (see [`Jump`]). Returns the transition's index, which is also its
    /// zero crossing's index and its priority (lower fires first).
    ///
    /// Errors: `from` is not a mode ([`Error::InvalidArgument`]). The destination is checked
    /// when the transition fires (it is returned by `jump`).
    pub fn add_transition(
        &mut self,
        name: impl Into<String>,
        from: usize,
        guard: Guard,
        jump: impl Fn(f64, &[f64], &[f64]) -> Result<Jump> + 'static,
    ) -> Result<usize> {
        let name = name.into();
        if from >= self.modes.len() {
            return Err(Error::invalid(
                &self.name,
                format!(
                    "transition '{name}': source mode {from} does not exist (modes: {})",
                    self.mode_list()
                ),
            ));
        }
        let m = &self.modes[from];
        if let Some(i) = guard.max_state_index().filter(|&i| i >= m.nd + m.nc) {
            return Err(Error::invalid(
                &self.name,
                format!(
                    "transition '{name}': guard {} reads x[{i}], but mode '{}' has {} state(s)",
                    guard.describe(),
                    m.name,
                    m.nd + m.nc
                ),
            ));
        }
        self.transitions.push(Transition {
            name,
            from,
            guard,
            jump: Box::new(jump),
        });
        self.rebuild();
        Ok(self.transitions.len() - 1)
    }

    /// Sets the mode the default initial state starts in (mode 0 unless set).
    pub fn set_initial_mode(&mut self, mode: usize) -> Result<()> {
        if mode >= self.modes.len() {
            return Err(Error::invalid(
                &self.name,
                format!(
                    "initial mode {mode} does not exist (modes: {})",
                    self.mode_list()
                ),
            ));
        }
        self.initial_mode = mode;
        Ok(())
    }

    /// Declares that the guards and transition functions do not depend on `t` explicitly, so
    /// that the hybrid system is time invariant when all its modes are (default: false).
    pub fn set_time_invariant_transitions(&mut self, yes: bool) {
        self.time_invariant_transitions = yes;
    }

    /// Sets the input frame (it must have `num_inputs()` coordinates).
    pub fn set_input_frame(&mut self, frame: Frame) -> Result<()> {
        self.check_dim("input frame", self.num_inputs(), frame.dim())?;
        self.input_frame = Some(frame);
        Ok(())
    }

    /// Sets the output frame (it must have `num_outputs()` coordinates).
    pub fn set_output_frame(&mut self, frame: Frame) -> Result<()> {
        self.check_dim("output frame", self.num_outputs(), frame.dim())?;
        self.output_frame = Some(frame);
        Ok(())
    }

    /// Sets the state frame (it must have `num_states()` coordinates; add modes first).
    pub fn set_state_frame(&mut self, frame: Frame) -> Result<()> {
        self.check_dim("state frame", self.num_states(), frame.dim())?;
        self.state_frame = Some(frame);
        Ok(())
    }

    /// Number of modes.
    pub fn num_modes(&self) -> usize {
        self.modes.len()
    }

    /// Number of transitions.
    pub fn num_transitions(&self) -> usize {
        self.transitions.len()
    }

    /// The name of mode `mode`.
    pub fn mode_name(&self, mode: usize) -> Option<&str> {
        self.modes.get(mode).map(|m| m.name.as_str())
    }

    /// The index of the mode called `name`.
    pub fn mode_index(&self, name: &str) -> Option<usize> {
        self.modes.iter().position(|m| m.name == name)
    }

    /// The system of mode `mode`.
    pub fn mode_system(&self, mode: usize) -> Option<&dyn System> {
        self.modes.get(mode).map(|m| &*m.sys)
    }

    /// The name of transition `transition`.
    pub fn transition_name(&self, transition: usize) -> Option<&str> {
        self.transitions.get(transition).map(|t| t.name.as_str())
    }

    /// The source mode of transition `transition`.
    pub fn transition_source(&self, transition: usize) -> Option<usize> {
        self.transitions.get(transition).map(|t| t.from)
    }

    /// The guard of transition `transition`.
    pub fn guard(&self, transition: usize) -> Option<&Guard> {
        self.transitions.get(transition).map(|t| &t.guard)
    }

    /// The mode the default initial state starts in.
    pub fn initial_mode(&self) -> usize {
        self.initial_mode
    }

    /// What zero crossing `index` is: a transition's guard or a mode's own zero crossing.
    pub fn zero_crossing_description(&self, index: usize) -> String {
        if let Some(tr) = self.transitions.get(index) {
            return format!(
                "guard {} of transition '{}' (#{index}) out of mode '{}'",
                tr.guard.describe(),
                tr.name,
                self.modes[tr.from].name
            );
        }
        for m in &self.modes {
            if index >= m.zc_offset && index < m.zc_offset + m.nz {
                return format!(
                    "zero crossing {} of mode '{}' (system '{}')",
                    index - m.zc_offset,
                    m.name,
                    m.sys.name()
                );
            }
        }
        format!("no zero crossing {index}")
    }

    /// The active mode of hybrid state `x` (`x[0]`), checked.
    pub fn active_mode(&self, x: &[f64]) -> Result<usize> {
        self.active(f64::NAN, x)
    }

    /// The active mode's own state `[x_d_m; x_c_m]` out of hybrid state `x`.
    pub fn mode_state(&self, x: &[f64]) -> Result<Vec<f64>> {
        let m = &self.modes[self.active_mode(x)?];
        let mut xm = vec![0.0; m.nd + m.nc];
        self.gather(m, x, &mut xm);
        Ok(xm)
    }

    /// The hybrid state for mode `mode` with the mode's own state `xm`.
    pub fn hybrid_state(&self, mode: usize, xm: &[f64]) -> Result<Vec<f64>> {
        let Some(m) = self.modes.get(mode) else {
            return Err(Error::invalid(
                &self.name,
                format!("mode {mode} does not exist (modes: {})", self.mode_list()),
            ));
        };
        if xm.len() != m.nd + m.nc {
            return Err(Error::WrongSize {
                system: self.name.clone(),
                what: format!("state of mode '{}'", m.name),
                expected: m.nd + m.nc,
                got: xm.len(),
            });
        }
        let mut x = vec![0.0; self.num_states()];
        x[0] = mode as f64;
        self.scatter(m, xm, &mut x);
        Ok(x)
    }

    fn check_dim(&self, what: &str, expected: usize, got: usize) -> Result<()> {
        if expected != got {
            return Err(Error::WrongSize {
                system: self.name.clone(),
                what: what.into(),
                expected,
                got,
            });
        }
        Ok(())
    }

    fn mode_list(&self) -> String {
        if self.modes.is_empty() {
            return "none".into();
        }
        self.modes
            .iter()
            .enumerate()
            .map(|(i, m)| format!("{i} '{}'", m.name))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Recomputes the layout after a mode or transition was added.
    fn rebuild(&mut self) {
        self.nd = self.modes.iter().map(|m| m.nd).max().unwrap_or(0);
        self.nc = self.modes.iter().map(|m| m.nc).max().unwrap_or(0);
        self.rates.clear();
        let mut offset = self.transitions.len();
        for m in &mut self.modes {
            m.rate_map.clear();
            for r in m.sys.sample_times() {
                let k = match self.rates.iter().position(|q| q.same_as(&r)) {
                    Some(k) => k,
                    None => {
                        self.rates.push(r);
                        self.rates.len() - 1
                    }
                };
                m.rate_map.push(k);
            }
            m.zc_offset = offset;
            offset += m.nz;
        }
        self.nz = offset;
        self.outgoing = vec![Vec::new(); self.modes.len()];
        for (j, tr) in self.transitions.iter().enumerate() {
            self.outgoing[tr.from].push(j);
        }
        self.state_frame = self
            .state_frame
            .take()
            .filter(|f| f.dim() == 1 + self.nd + self.nc);
    }

    /// Called on every derivative and zero-crossing evaluation: the check is a cast and two
    /// compares (`fract` is a libm call on baseline x86-64), the error is built out of line.
    #[inline]
    fn active(&self, t: f64, x: &[f64]) -> Result<usize> {
        let v = x[0];
        let k = v as usize;
        if v >= 0.0 && k as f64 == v && k < self.modes.len() {
            return Ok(k);
        }
        Err(self.not_a_mode(t, v))
    }

    #[cold]
    #[inline(never)]
    fn not_a_mode(&self, t: f64, v: f64) -> Error {
        Error::BadTransition {
            system: self.name.clone(),
            t,
            message: format!(
                "state 'mode' (x[0]) = {v} is not the index of a mode (modes: {})",
                self.mode_list()
            ),
        }
    }

    /// Calls `f` with the mode's own state out of the hybrid state `x`.
    #[inline]
    fn with_mode_state<R>(&self, m: &Mode, x: &[f64], f: impl FnOnce(&[f64]) -> R) -> R {
        let n = m.nd + m.nc;
        if m.nd == self.nd || m.nc == 0 {
            f(&x[1..1 + n])
        } else if n <= STACK {
            let mut buf = [0.0; STACK];
            self.gather(m, x, &mut buf[..n]);
            f(&buf[..n])
        } else {
            let mut buf = vec![0.0; n];
            self.gather(m, x, &mut buf);
            f(&buf)
        }
    }

    fn gather(&self, m: &Mode, x: &[f64], out: &mut [f64]) {
        out[..m.nd].copy_from_slice(&x[1..1 + m.nd]);
        out[m.nd..].copy_from_slice(&x[1 + self.nd..1 + self.nd + m.nc]);
    }

    /// Writes the mode's own state into the hybrid state (all other slots zero).
    fn scatter(&self, m: &Mode, xm: &[f64], x: &mut [f64]) {
        x[1..].fill(0.0);
        x[1..1 + m.nd].copy_from_slice(&xm[..m.nd]);
        x[1 + self.nd..1 + self.nd + m.nc].copy_from_slice(&xm[m.nd..]);
    }

    /// Index into the hybrid state of the mode's state element `j`.
    fn slot_of(&self, m: &Mode, j: usize) -> usize {
        if j < m.nd {
            1 + j
        } else {
            1 + self.nd + (j - m.nd)
        }
    }

    fn bad_transition(&self, t: f64, j: usize, message: String) -> Error {
        let tr = &self.transitions[j];
        Error::BadTransition {
            system: self.name.clone(),
            t,
            message: format!(
                "transition '{}' (#{j}) out of mode '{}' (#{}): {message}",
                tr.name, self.modes[tr.from].name, tr.from
            ),
        }
    }

    /// Fires transition `j` from the mode state `xm`; writes the new hybrid state into `x`.
    /// Returns the outcome (stop by status, iterate when a guard of the new mode holds).
    fn fire(&self, t: f64, j: usize, xm: &[f64], x: &mut [f64], u: &[f64]) -> Result<EventOutcome> {
        let jump = (self.transitions[j].jump)(t, xm, u)?;
        let Some(dest) = self.modes.get(jump.mode) else {
            return Err(self.bad_transition(
                t,
                j,
                format!(
                    "destination mode {} does not exist (modes: {})",
                    jump.mode,
                    self.mode_list()
                ),
            ));
        };
        let n_dest = dest.nd + dest.nc;
        if jump.state.len() != n_dest {
            return Err(self.bad_transition(
                t,
                j,
                format!(
                    "returned a state of {} elements for destination mode '{}' (#{}), which has {n_dest} states",
                    jump.state.len(),
                    dest.name,
                    jump.mode
                ),
            ));
        }
        let stop = match jump.status {
            STATUS_CONTINUE => false,
            STATUS_STOP => true,
            s => {
                return Err(self.bad_transition(
                    t,
                    j,
                    format!(
                        "returned status {s} (expected {STATUS_CONTINUE} to continue or {STATUS_STOP} to stop)"
                    ),
                ))
            }
        };
        x[0] = jump.mode as f64;
        self.scatter(dest, &jump.state, x);
        if stop {
            return Ok(EventOutcome::STOP);
        }
        let again = self.outgoing[jump.mode]
            .iter()
            .any(|&k| self.transitions[k].guard.eval(t, &jump.state, u) <= 0.0);
        Ok(EventOutcome {
            stop: false,
            iterate: again,
        })
    }
}

impl System for HybridSystem {
    /// The active mode, `x[0]`.
    fn integer_states(&self) -> Vec<usize> {
        vec![0]
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn num_continuous_states(&self) -> usize {
        self.nc
    }
    fn num_discrete_states(&self) -> usize {
        1 + self.nd
    }
    fn num_inputs(&self) -> usize {
        self.modes.first().map_or(0, |m| m.sys.num_inputs())
    }
    fn num_outputs(&self) -> usize {
        self.modes.first().map_or(0, |m| m.sys.num_outputs())
    }
    fn direct_feedthrough(&self) -> bool {
        self.modes.iter().any(|m| m.sys.direct_feedthrough())
    }
    fn feedthrough(&self, output: usize, input: usize) -> bool {
        self.modes.iter().any(|m| m.sys.feedthrough(output, input))
    }
    fn time_invariant(&self) -> bool {
        self.time_invariant_transitions && self.modes.iter().all(|m| m.sys.time_invariant())
    }
    fn is_smooth(&self) -> bool {
        false
    }
    /// Hybrid (always, even without transitions yet), general structure, stochastic when a
    /// mode is.
    fn kind(&self) -> SystemKind {
        SystemKind {
            hybrid: true,
            stochastic: self.modes.iter().any(|m| m.sys.kind().stochastic),
            ..SystemKind::GENERAL
        }
    }
    fn sample_times(&self) -> Vec<SampleTime> {
        self.rates.clone()
    }
    fn input_frame(&self) -> Frame {
        if let Some(f) = &self.input_frame {
            return f.clone();
        }
        match self.modes.first() {
            Some(m) => m.sys.input_frame(),
            None => Frame::indexed(format!("{}_u", self.name), "u", 0),
        }
    }
    fn output_frame(&self) -> Frame {
        if let Some(f) = &self.output_frame {
            return f.clone();
        }
        match self.modes.first() {
            Some(m) => m.sys.output_frame(),
            None => Frame::indexed(format!("{}_y", self.name), "y", 0),
        }
    }
    fn state_frame(&self) -> Frame {
        if let Some(f) = &self.state_frame {
            return f.clone();
        }
        let frames: Vec<Vec<String>> = self
            .modes
            .iter()
            .map(|m| m.sys.state_frame().coordinates().to_vec())
            .collect();
        let mut names = vec!["mode".to_string()];
        let mut slot = |kind: &str, s: usize, pick: &dyn Fn(&Mode) -> Option<usize>| {
            let mut agreed: Option<&str> = None;
            let mut ok = true;
            for (m, f) in self.modes.iter().zip(&frames) {
                if let Some(i) = pick(m) {
                    let c = f.get(i).map(String::as_str).unwrap_or("");
                    match agreed {
                        None => agreed = Some(c),
                        Some(a) if a == c => {}
                        Some(_) => ok = false,
                    }
                }
            }
            let name = match agreed {
                Some(a) if ok && !a.is_empty() && !names.iter().any(|n| n == a) => a.to_string(),
                _ => format!("{kind}[{s}]"),
            };
            names.push(name);
        };
        for s in 0..self.nd {
            slot("xd", s, &|m: &Mode| (s < m.nd).then_some(s));
        }
        for s in 0..self.nc {
            slot("xc", s, &|m: &Mode| (s < m.nc).then_some(m.nd + s));
        }
        Frame::new(format!("{}_x", self.name), names)
    }
    fn initial_state(&self, t0: f64, u: &[f64], x: &mut [f64]) {
        x.fill(0.0);
        let Some(m) = self.modes.get(self.initial_mode) else {
            return;
        };
        x[0] = self.initial_mode as f64;
        let mut xm = vec![0.0; m.nd + m.nc];
        m.sys.initial_state(t0, u, &mut xm);
        self.scatter(m, &xm, x);
    }
    #[inline]
    fn dynamics(&self, t: f64, x: &[f64], u: &[f64], xcdot: &mut [f64]) -> Result<()> {
        let m = &self.modes[self.active(t, x)?];
        let nc = m.nc;
        self.with_mode_state(m, x, |xm| m.sys.dynamics(t, xm, u, &mut xcdot[..nc]))?;
        xcdot[nc..].fill(0.0);
        Ok(())
    }
    fn update(
        &self,
        t: f64,
        hits: &[usize],
        x: &[f64],
        u: &[f64],
        xd_next: &mut [f64],
    ) -> Result<()> {
        xd_next.copy_from_slice(&x[..1 + self.nd]);
        let m = &self.modes[self.active(t, x)?];
        if m.nd == 0 {
            return Ok(());
        }
        let local: Vec<usize> = m
            .rate_map
            .iter()
            .enumerate()
            .filter(|(_, k)| hits.contains(k))
            .map(|(l, _)| l)
            .collect();
        if local.is_empty() {
            return Ok(());
        }
        let mut next = vec![0.0; m.nd];
        self.with_mode_state(m, x, |xm| m.sys.update(t, &local, xm, u, &mut next))?;
        xd_next[1..1 + m.nd].copy_from_slice(&next);
        Ok(())
    }
    #[inline]
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) -> Result<()> {
        let m = &self.modes[self.active(t, x)?];
        self.with_mode_state(m, x, |xm| m.sys.output(t, xm, u, y))
    }
    fn num_zero_crossings(&self) -> usize {
        self.nz
    }
    fn zero_crossings(&self, t: f64, x: &[f64], u: &[f64], z: &mut [f64]) -> Result<()> {
        z.fill(1.0);
        let mi = self.active(t, x)?;
        let m = &self.modes[mi];
        self.with_mode_state(m, x, |xm| {
            for &j in &self.outgoing[mi] {
                z[j] = self.transitions[j].guard.eval(t, xm, u);
            }
            if m.nz > 0 {
                m.sys
                    .zero_crossings(t, xm, u, &mut z[m.zc_offset..m.zc_offset + m.nz])
            } else {
                Ok(())
            }
        })
    }
    fn handle_event(
        &self,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        triggered: &[usize],
    ) -> Result<EventOutcome> {
        let mi = self.active(t, x)?;
        let m = &self.modes[mi];
        let mut xm = vec![0.0; m.nd + m.nc];
        self.gather(m, x, &mut xm);
        let mut outcome = EventOutcome::CONTINUE;
        let own: Vec<usize> = triggered
            .iter()
            .filter(|&&i| i >= m.zc_offset && i < m.zc_offset + m.nz)
            .map(|&i| i - m.zc_offset)
            .collect();
        if !own.is_empty() {
            outcome = m.sys.handle_event(t, &mut xm, u, &own)?;
            self.scatter(m, &xm, x);
        }
        // Priority: the lowest-index transition out of the active mode among those that fired.
        let fired = triggered
            .iter()
            .copied()
            .filter(|&j| j < self.transitions.len())
            .find(|&j| self.transitions[j].from == mi);
        if let Some(j) = fired {
            outcome = outcome.merge(self.fire(t, j, &xm, x, u)?);
        }
        Ok(outcome)
    }
    fn dynamics_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<bool> {
        let m = &self.modes[self.active(t, x)?];
        let (nm, nu, rows) = (m.nd + m.nc, u.len(), self.nc);
        let mut a = vec![0.0; m.nc * nm];
        let mut b = vec![0.0; m.nc * nu];
        if !self.with_mode_state(m, x, |xm| m.sys.dynamics_jacobian(t, xm, u, &mut a, &mut b))? {
            return Ok(false);
        }
        dfdx.fill(0.0);
        dfdu.fill(0.0);
        for j in 0..nm {
            let col = self.slot_of(m, j);
            dfdx[col * rows..col * rows + m.nc].copy_from_slice(&a[j * m.nc..(j + 1) * m.nc]);
        }
        for j in 0..nu {
            dfdu[j * rows..j * rows + m.nc].copy_from_slice(&b[j * m.nc..(j + 1) * m.nc]);
        }
        Ok(true)
    }
    fn output_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dgdx: &mut [f64],
        dgdu: &mut [f64],
    ) -> Result<bool> {
        let m = &self.modes[self.active(t, x)?];
        let (nm, ny) = (m.nd + m.nc, self.num_outputs());
        let mut c = vec![0.0; ny * nm];
        if !self.with_mode_state(m, x, |xm| m.sys.output_jacobian(t, xm, u, &mut c, dgdu))? {
            return Ok(false);
        }
        dgdx.fill(0.0);
        for j in 0..nm {
            let col = self.slot_of(m, j);
            dgdx[col * ny..(col + 1) * ny].copy_from_slice(&c[j * ny..(j + 1) * ny]);
        }
        Ok(true)
    }
    fn input_limits(&self) -> Option<InputLimits> {
        let first = self.modes.first()?.sys.input_limits()?;
        self.modes[1..]
            .iter()
            .all(|m| m.sys.input_limits().as_ref() == Some(&first))
            .then_some(first)
    }
    fn parameters(&self) -> Vec<Parameter> {
        let mut out = Vec::new();
        for m in &self.modes {
            for mut p in m.sys.parameters() {
                p.name = format!("{}.{}", m.name, p.name);
                out.push(p);
            }
        }
        out
    }
    fn set_parameter(&mut self, index: usize, value: f64) -> Result<()> {
        let mut k = index;
        for m in &mut self.modes {
            let n = m.sys.parameters().len();
            if k < n {
                m.sys.set_parameter(k, value)?;
                // A parameter may change a mode's sample times.
                self.rebuild();
                return Ok(());
            }
            k -= n;
        }
        Err(Error::invalid(
            &self.name,
            format!("no parameter with index {index}"),
        ))
    }
}
