//! FMU states: the instance's complete state ([`Saved`]), kept as values by
//! `GetFMUstate` (saving over an earlier state of the instance copies into its buffers,
//! allocating nothing, so a master that saves before every step pays a copy) and written in
//! the byte format of [`state`](crate::state) only when serialized. The simulator's whole
//! stepping state is saved ([`drake_core::SimulatorState`]), so a run continued after
//! setting a state is bit for bit the run continued after getting it, in Model Exchange and
//! Co-Simulation alike, for both FMI versions.

use drake_core::analysis::Pending;
use drake_core::{SimulatorState, System};

use super::{Failure, Instance, Interface, Outcome, Status};
use crate::fsm::Phase;
use crate::state::{Reader, Writer};

/// A saved FMU state: every field of an instance's state.
#[derive(Clone, Debug)]
pub struct Saved {
    token: String,
    co_simulation: bool,
    counts: [usize; 6],
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    stopped: bool,
    event_pending: bool,
    clocks_active: u64,
    previous: Vec<f64>,
    u: Vec<f64>,
    params: Vec<f64>,
    sim: SimulatorState,
}

impl Saved {
    /// The state in the byte format of [`state`](crate::state) (what `SerializeFMUstate`
    /// writes and [`Instance::read_state`] reads).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::new(&self.token, self.co_simulation);
        w.u32(self.phase.bit() as u32);
        w.counts(&self.counts);
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(f64::NAN));
        w.f64(self.tolerance.unwrap_or(f64::NAN));
        w.u32(u32::from(self.stopped));
        w.u32(u32::from(self.event_pending));
        w.i64(self.clocks_active as i64);
        w.f64s(&self.previous);
        w.f64s(&self.u);
        w.f64s(&self.params);
        let s = &self.sim;
        w.f64(s.t);
        w.f64s(&s.x);
        w.f64s(&s.u);
        w.u32(u32::from(s.initialized));
        w.u32(u32::from(s.stopped));
        w.u32(u32::from(s.inputs_changed));
        let m = &s.integrator;
        w.f64(m.h);
        w.f64(m.facold);
        w.u32(u32::from(m.last_rejected));
        w.u32(u32::from(m.f0_valid));
        w.f64s(&m.f0);
        let e = &s.events;
        w.f64s(&e.z_ref);
        w.u32(e.pending.code());
        w.u32(e.passes as u32);
        w.f64(e.last_event_t);
        w.u32(e.zeno_count as u32);
        for &k in &e.next_k {
            w.i64(k);
        }
        w.finish()
    }
}

impl<S: System + 'static> Instance<S> {
    fn counts(&self) -> [usize; 6] {
        let l = &self.layout;
        [
            l.n(),
            l.nu,
            l.nz,
            l.parameters.len(),
            l.sample_times.len(),
            l.nc,
        ]
    }

    /// Refuses when the model cannot save its state (`canGetAndSetFMUstate = false`).
    fn check_saveable(&self) -> Outcome<()> {
        if self.options.can_get_and_set_fmu_state {
            return Ok(());
        }
        Err(Failure::usage(
            "this FMU cannot save or restore its state (canGetAndSetFMUstate = false: its model keeps state outside the state vector)",
        ))
    }

    /// Whether `s` was saved by an instance of this model and interface, with its sizes.
    fn fits(&self, s: &Saved) -> bool {
        s.token == self.token()
            && s.co_simulation == (self.interface == Interface::CoSimulation)
            && s.counts == self.counts()
    }

    /// The instance's complete state.
    pub fn save(&mut self) -> Outcome<Saved> {
        self.check_saveable()?;
        Ok(Saved {
            token: self.token().to_string(),
            co_simulation: self.interface == Interface::CoSimulation,
            counts: self.counts(),
            phase: self.phase,
            start_time: self.start_time,
            stop_time: self.stop_time,
            tolerance: self.tolerance,
            stopped: self.stopped,
            event_pending: self.event_pending,
            clocks_active: self.clocks_active,
            previous: self.previous.clone(),
            u: self.u.clone(),
            params: self.params.clone(),
            sim: self.sim.snapshot(),
        })
    }

    /// The instance's complete state saved over `s`: copied into its buffers when `s` fits
    /// this instance (no allocation), else replaced. On an error `s` is unchanged.
    pub fn save_over(&mut self, s: &mut Saved) -> Outcome {
        self.check_saveable()?;
        if !self.fits(s) {
            *s = self.save()?;
            return Ok(Status::Ok);
        }
        s.phase = self.phase;
        s.start_time = self.start_time;
        s.stop_time = self.stop_time;
        s.tolerance = self.tolerance;
        s.stopped = self.stopped;
        s.event_pending = self.event_pending;
        s.clocks_active = self.clocks_active;
        s.previous.copy_from_slice(&self.previous);
        s.u.copy_from_slice(&self.u);
        s.params.copy_from_slice(&self.params);
        self.sim.snapshot_into(&mut s.sim);
        Ok(Status::Ok)
    }

    /// Reads a state written by [`Saved::to_bytes`], checking every field against this
    /// instance (model, interface, sizes, codes) before anything is kept.
    pub fn read_state(&self, bytes: &[u8]) -> Outcome<Saved> {
        let l = &self.layout;
        let bad = Failure::usage;
        let co_simulation = self.interface == Interface::CoSimulation;
        let mut r = Reader::new(bytes, self.token(), co_simulation).map_err(bad)?;
        let phase_bits = r.u32().map_err(bad)?;
        let counts = self.counts();
        r.expect_counts(&counts).map_err(bad)?;
        let [n, nu, nz, np, nr, nc] = counts;
        let start_time = r.f64().map_err(bad)?;
        let stop = r.f64().map_err(bad)?;
        let tol = r.f64().map_err(bad)?;
        let stopped = r.u32().map_err(bad)? != 0;
        let event_pending = r.u32().map_err(bad)? != 0;
        let clocks_active = r.i64().map_err(bad)? as u64;
        let previous = r.f64s(l.nd).map_err(bad)?;
        let u = r.f64s(nu).map_err(bad)?;
        let params = r.f64s(np).map_err(bad)?;
        let mut s = self.sim.snapshot();
        s.t = r.f64().map_err(bad)?;
        s.x = r.f64s(n).map_err(bad)?;
        s.u = r.f64s(nu).map_err(bad)?;
        s.initialized = r.u32().map_err(bad)? != 0;
        s.stopped = r.u32().map_err(bad)? != 0;
        s.inputs_changed = r.u32().map_err(bad)? != 0;
        s.integrator.h = r.f64().map_err(bad)?;
        s.integrator.facold = r.f64().map_err(bad)?;
        s.integrator.last_rejected = r.u32().map_err(bad)? != 0;
        s.integrator.f0_valid = r.u32().map_err(bad)? != 0;
        s.integrator.f0 = r.f64s(nc).map_err(bad)?;
        s.events.z_ref = r.f64s(nz).map_err(bad)?;
        let code = r.u32().map_err(bad)?;
        s.events.pending = Pending::from_code(code)
            .ok_or_else(|| bad(format!("invalid saved event state {code}")))?;
        s.events.passes = r.u32().map_err(bad)? as usize;
        s.events.last_event_t = r.f64().map_err(bad)?;
        s.events.zeno_count = r.u32().map_err(bad)? as usize;
        s.events.next_k = (0..nr)
            .map(|_| r.i64())
            .collect::<Result<_, _>>()
            .map_err(bad)?;
        r.end().map_err(bad)?;
        let phase = u16::try_from(phase_bits)
            .ok()
            .and_then(Phase::from_bit)
            .filter(|&p| p != Phase::Fatal)
            .ok_or_else(|| bad(format!("invalid saved phase {phase_bits}")))?;
        Ok(Saved {
            token: self.token().to_string(),
            co_simulation,
            counts,
            phase,
            start_time,
            stop_time: (!stop.is_nan()).then_some(stop),
            tolerance: (!tol.is_nan()).then_some(tol),
            stopped,
            event_pending,
            clocks_active,
            previous,
            u,
            params,
            sim: s,
        })
    }

    /// Restores a state saved by [`save`](Self::save) or read by
    /// [`read_state`](Self::read_state) (refused, changing nothing, when it belongs to another
    /// model, interface or size).
    pub fn restore(&mut self, s: &Saved) -> Outcome {
        self.check_saveable()?;
        if !self.fits(s) {
            return Err(Failure::usage(format!(
                "the FMU state belongs to another model, interface or size ({}, {})",
                s.token,
                if s.co_simulation {
                    "Co-Simulation"
                } else {
                    "Model Exchange"
                }
            )));
        }
        if s.phase == Phase::Fatal {
            return Err(Failure::usage("the FMU state was saved in the fatal phase"));
        }
        // Apply: parameters first (they may change the system), then the stepping state.
        for (i, &v) in s.params.iter().enumerate() {
            if self.params[i].to_bits() != v.to_bits() {
                self.sim
                    .set_parameter(i, v)
                    .map_err(|e| Failure::model(format!("restoring parameter {i}: {e}")))?;
                self.params[i] = v;
            }
        }
        self.sim
            .set_options(super::sim_options(&self.options, s.tolerance))
            .and_then(|()| self.sim.restore(&s.sim))
            .map_err(|e| Failure::model(e.to_string()))?;
        self.phase = s.phase;
        self.event_pending = s.event_pending;
        self.clocks_active = s.clocks_active;
        self.previous.copy_from_slice(&s.previous);
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.tolerance = s.tolerance;
        self.stopped = s.stopped;
        self.u.copy_from_slice(&s.u);
        Ok(Status::Ok)
    }
}
