//! FMU states: the instance's complete state in the byte format of [`state`](crate::state).
//! The simulator's whole stepping state is saved ([`drake_core::SimulatorState`]), so a run
//! continued after setting a state is bit for bit the run continued after getting it, in
//! Model Exchange and Co-Simulation alike, for both FMI versions.

use drake_core::analysis::Pending;
use drake_core::System;

use super::{Failure, Instance, Interface, Outcome, Status};
use crate::fsm::Phase;
use crate::state::{Reader, Writer};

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

    /// The instance's complete state.
    pub fn save(&mut self) -> Outcome<Vec<u8>> {
        let mut bytes = Vec::new();
        self.save_into(&mut bytes)?;
        Ok(bytes)
    }

    /// The instance's complete state written over `bytes` (its allocation reused: a master
    /// that saves before every step, to retry a discarded one, allocates nothing after the
    /// first save). On an error `bytes` is unchanged.
    pub fn save_into(&mut self, bytes: &mut Vec<u8>) -> Outcome {
        self.check_saveable()?;
        let buf = std::mem::take(bytes);
        let mut w = Writer::reusing(buf, self.token(), self.interface == Interface::CoSimulation);
        w.u32(self.phase.bit() as u32);
        w.counts(&self.counts());
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(f64::NAN));
        w.f64(self.tolerance.unwrap_or(f64::NAN));
        w.u32(u32::from(self.stopped));
        w.u32(u32::from(self.event_pending));
        w.i64(self.clocks_active as i64);
        w.f64s(&self.previous);
        w.f64s(&self.u);
        w.f64s(&self.params);
        self.sim.snapshot_into(&mut self.scratch);
        let s = &self.scratch;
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
        *bytes = w.finish();
        Ok(Status::Ok)
    }

    /// Restores a state written by [`save`](Self::save): every field is read and checked
    /// before anything changes.
    pub fn restore(&mut self, bytes: &[u8]) -> Outcome {
        self.check_saveable()?;
        let l = &self.layout;
        let bad = Failure::usage;
        let mut r = Reader::new(
            bytes,
            self.token(),
            self.interface == Interface::CoSimulation,
        )
        .map_err(bad)?;
        let phase_bits = r.u32().map_err(bad)?;
        r.expect_counts(&self.counts()).map_err(bad)?;
        let (n, nu, nz, np, nr, nc) = (
            l.n(),
            l.nu,
            l.nz,
            l.parameters.len(),
            l.sample_times.len(),
            l.nc,
        );
        let start_time = r.f64().map_err(bad)?;
        let stop = r.f64().map_err(bad)?;
        let tol = r.f64().map_err(bad)?;
        let stopped = r.u32().map_err(bad)? != 0;
        let event_pending = r.u32().map_err(bad)? != 0;
        let clocks_active = r.i64().map_err(bad)? as u64;
        let previous = r.f64s(self.layout.nd).map_err(bad)?;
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
        // Apply: parameters first (they may change the system), then the stepping state.
        for (i, &v) in params.iter().enumerate() {
            if self.params[i].to_bits() != v.to_bits() {
                self.sim
                    .set_parameter(i, v)
                    .map_err(|e| Failure::model(format!("restoring parameter {i}: {e}")))?;
                self.params[i] = v;
            }
        }
        let tolerance = (!tol.is_nan()).then_some(tol);
        self.sim
            .set_options(super::sim_options(&self.options, tolerance))
            .and_then(|()| self.sim.restore(&s))
            .map_err(|e| Failure::model(e.to_string()))?;
        self.phase = phase;
        self.event_pending = event_pending;
        self.clocks_active = clocks_active;
        self.previous = previous;
        self.start_time = start_time;
        self.stop_time = (!stop.is_nan()).then_some(stop);
        self.tolerance = tolerance;
        self.stopped = stopped;
        self.u = u;
        Ok(Status::Ok)
    }
}
