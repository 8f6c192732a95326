//! Directional derivatives: exact where the system gives its jacobians, else central
//! differences with one Richardson step.

use drake_core::System;

use super::{Failure, Instance, Outcome};
use crate::ffi::*;
use crate::layout::Role;

impl<S: System + 'static> Instance<S> {
    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J dv_known` with J the partial
    /// derivatives of the unknowns (derivatives, outputs) with respect to the knowns (states,
    /// inputs). Exact when the system provides jacobians, else Richardson-extrapolated central
    /// differences.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Outcome {
        let call = "fmi2GetDirectionalDerivative";
        let (n, nd, nc, nu, ny) = (
            self.layout.n(),
            self.layout.nd,
            self.layout.nc,
            self.layout.nu,
            self.layout.ny,
        );
        let mut dx = vec![0.0; n];
        let mut du = vec![0.0; nu];
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = self.real_var(vr, call)?;
            if !dv.is_finite() {
                return Err(Failure::usage(format!(
                    "{call}: seed {dv} for '{}' is not finite",
                    v.name
                )));
            }
            match v.role {
                Role::ContinuousState(i) | Role::DiscreteState(i) => dx[i] += dv,
                Role::Input(i) => du[i] += dv,
                _ => {
                    return Err(Failure::usage(format!(
                        "{call}: '{}' is not a known (a state or an input)",
                        v.name
                    )))
                }
            }
        }
        let targets = unknowns
            .iter()
            .map(|&vr| {
                let v = self.real_var(vr, call)?;
                match v.role {
                    Role::Derivative(i) => Ok(i),
                    Role::Output(i) => Ok(nc + i),
                    _ => Err(Failure::usage(format!(
                        "{call}: '{}' is not an unknown (a derivative or an output)",
                        v.name
                    ))),
                }
            })
            .collect::<Outcome<Vec<usize>>>()?;
        let sys = self.sim.system();
        let (t, x, u) = (self.sim.time(), self.sim.state().to_vec(), self.u.clone());
        let merr = |e: drake_core::Error| Failure::model(format!("{call}: {e}"));
        // Exact jacobians where the system has them.
        let mut jv = vec![0.0; nc + ny];
        let mut exact_f = nc == 0;
        let mut exact_g = ny == 0;
        if nc > 0 {
            let (mut a, mut b) = (vec![0.0; nc * n], vec![0.0; nc * nu]);
            if sys
                .dynamics_jacobian(t, &x, &u, &mut a, &mut b)
                .map_err(merr)?
            {
                for r in 0..nc {
                    jv[r] = (0..n).map(|c| a[c * nc + r] * dx[c]).sum::<f64>()
                        + (0..nu).map(|c| b[c * nc + r] * du[c]).sum::<f64>();
                }
                exact_f = true;
            }
        }
        if ny > 0 {
            let (mut c, mut d) = (vec![0.0; ny * n], vec![0.0; ny * nu]);
            if sys
                .output_jacobian(t, &x, &u, &mut c, &mut d)
                .map_err(merr)?
            {
                for r in 0..ny {
                    jv[nc + r] = (0..n).map(|k| c[k * ny + r] * dx[k]).sum::<f64>()
                        + (0..nu).map(|k| d[k * ny + r] * du[k]).sum::<f64>();
                }
                exact_g = true;
            }
        }
        if !(exact_f && exact_g) {
            // Central differences along the seed direction, with one Richardson step:
            // error O(h^4) instead of O(h^2).
            let scale = x.iter().chain(&u).fold(1.0f64, |m, v| m.max(v.abs()));
            let dir = dx.iter().chain(&du).fold(0.0f64, |m, v| m.max(v.abs()));
            if dir > 0.0 {
                let h = f64::EPSILON.powf(0.2) * scale / dir;
                let mut xs = x.clone();
                let mut us = u.clone();
                let mut out = vec![0.0; nc + ny];
                let mut eval = |s: f64, out: &mut [f64]| -> Outcome<()> {
                    for i in 0..n {
                        xs[i] = x[i] + s * dx[i];
                    }
                    for i in 0..nu {
                        us[i] = u[i] + s * du[i];
                    }
                    let (f, g) = out.split_at_mut(nc);
                    if nc > 0 {
                        sys.dynamics(t, &xs, &us, f).map_err(merr)?;
                    }
                    if ny > 0 {
                        sys.output(t, &xs, &us, g).map_err(merr)?;
                    }
                    Ok(())
                };
                let mut central = |h: f64| -> Outcome<Vec<f64>> {
                    let mut plus = vec![0.0; nc + ny];
                    eval(h, &mut plus)?;
                    eval(-h, &mut out)?;
                    Ok(plus
                        .iter()
                        .zip(&out)
                        .map(|(p, m)| (p - m) / (2.0 * h))
                        .collect())
                };
                let d1 = central(h)?;
                let d2 = central(0.5 * h)?;
                for r in 0..nc + ny {
                    let fd = (4.0 * d2[r] - d1[r]) / 3.0;
                    if (r < nc && !exact_f) || (r >= nc && !exact_g) {
                        jv[r] = fd;
                    }
                }
            } else {
                for (r, v) in jv.iter_mut().enumerate() {
                    if (r < nc && !exact_f) || (r >= nc && !exact_g) {
                        *v = 0.0;
                    }
                }
            }
        }
        let _ = nd;
        for (out, &r) in dv_unknown.iter_mut().zip(&targets) {
            *out = jv[r];
        }
        Ok(fmi2Status::fmi2OK)
    }
}
