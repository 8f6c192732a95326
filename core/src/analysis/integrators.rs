//! The integration methods: one accepted step at a time, with dense output.
//!
//! Every method leaves the monomial coefficients (in `theta = (t - t0) / h`) of its continuous
//! extension for the step in `Workspace::dense`, so event location and trajectories treat all
//! methods alike.

use super::options::{Integrator, SimulationOptions, Stats};
use super::workspace::{
    check_finite, deriv, err_norm, initial_step, name_state, Accepted, Buf, SdirkWork, Stages,
    Workspace, FACOLD0,
};
use crate::error::Result;
use crate::framework::System;
use crate::trajectory::COEFFS;

/// Takes one accepted step from `(t0, x)` towards `t_end` (never past it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn step<S: System + ?Sized>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    t0: f64,
    t_end: f64,
    x: &[f64],
    u: &[f64],
    stats: &mut Stats,
) -> Result<Accepted> {
    let nc = ws.nc;
    let nd = x.len() - nc;
    if !ws.f0_valid {
        deriv(sys, t0, x, u, &mut ws.k[..nc], stats)?;
        check_finite(sys.name(), t0, "derivative", &ws.k[..nc])
            .map_err(|e| name_state(sys, e, nd))?;
        ws.f0_valid = true;
    }
    if nd > 0 {
        ws.xs[..nd].copy_from_slice(&x[..nd]);
        ws.x_new[..nd].copy_from_slice(&x[..nd]);
    }
    match ws.method {
        Integrator::DormandPrince45 => dopri5(sys, opts, ws, t0, t_end, x, u, stats),
        Integrator::DormandPrince853 => super::dop853::step(sys, opts, ws, t0, t_end, x, u, stats),
        Integrator::Rk4 { h } => fixed(sys, ws, t0, t_end, x, u, stats, h, true),
        Integrator::Euler { h } => fixed(sys, ws, t0, t_end, x, u, stats, h, false),
        Integrator::Sdirk4 => sdirk4(sys, opts, ws, t0, t_end, x, u, stats),
    }
}

// Dormand-Prince 5(4) coefficients (Hairer, Norsett & Wanner, Solving ODEs I, Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

#[allow(clippy::too_many_arguments)]
fn dopri5<S: System + ?Sized>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    t0: f64,
    t_end: f64,
    x: &[f64],
    u: &[f64],
    stats: &mut Stats,
) -> Result<Accepted> {
    let nc = ws.nc;
    let nd = x.len() - nc;
    if ws.h <= 0.0 {
        ws.h = if opts.initial_step > 0.0 {
            opts.initial_step
        } else {
            initial_step(sys, opts, ws, t0, x, u, stats, 5.0)?
        };
    }
    // Small systems: fixed-size stages (nc continuous states, nd discrete ones held constant
    // over the step), so that the loops unroll and the state stays in registers.
    macro_rules! fixed {
        ($nd:literal, $n:literal) => {{
            let mut st = Stages::<[f64; $n], [f64; $nd + $n]> {
                k: [[0.0; $n]; 7],
                xs: [0.0; $nd + $n],
                xn: [0.0; $nd + $n],
                err: [0.0; $n],
            };
            st.k[0].copy_from_slice(&ws.k[..$n]);
            st.xs[..$nd].copy_from_slice(&x[..$nd]);
            st.xn[..$nd].copy_from_slice(&x[..$nd]);
            let r = dopri5_with(sys, opts, ws, &mut st, t0, t_end, x, u, stats);
            if r.is_ok() {
                ws.k[6 * $n..7 * $n].copy_from_slice(&st.k[6]);
                ws.x_new.copy_from_slice(&st.xn);
            }
            r
        }};
    }
    match (nd, nc) {
        (0, 1) => fixed!(0, 1),
        (0, 2) => fixed!(0, 2),
        (0, 3) => fixed!(0, 3),
        (0, 4) => fixed!(0, 4),
        (1, 1) => fixed!(1, 1),
        (1, 2) => fixed!(1, 2),
        (1, 3) => fixed!(1, 3),
        (2, 2) => fixed!(2, 2),
        _ => {
            let mut st = ws
                .stages
                .take()
                .unwrap_or_else(|| Box::new(Stages::new(nc, x.len())));
            st.k[0].copy_from_slice(&ws.k[..nc]);
            st.xs[..nd].copy_from_slice(&x[..nd]);
            st.xn[..nd].copy_from_slice(&x[..nd]);
            let r = dopri5_with(sys, opts, ws, &mut *st, t0, t_end, x, u, stats);
            if r.is_ok() {
                ws.k[6 * nc..7 * nc].copy_from_slice(&st.k[6]);
                ws.x_new.copy_from_slice(&st.xn);
            }
            ws.stages = Some(st);
            r
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn dopri5_with<S: System + ?Sized, B: Buf, X: Buf>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    st: &mut Stages<B, X>,
    t0: f64,
    t_end: f64,
    x: &[f64],
    u: &[f64],
    stats: &mut Stats,
) -> Result<Accepted> {
    // With arrays the sizes are compile-time constants.
    let nc = B::LEN.unwrap_or(ws.nc);
    let nd = X::LEN.unwrap_or(x.len()) - nc;
    let xc = &x[nd..nd + nc];
    let (safe, facc1, facc2, beta) = (0.9, 5.0, 0.1, 0.04);
    let expo1 = 0.2 - beta * 0.75;
    let mut nan_seen = false;
    loop {
        let (h, last) = ws.propose_step(sys.name(), opts, t0, t_end, nan_seen)?;
        let [k1, k2, k3, k4, k5, k6, k7] = &mut st.k;
        let (k1, k2, k3, k4, k5, k6, k7) = (k1.m(), k2.m(), k3.m(), k4.m(), k5.m(), k6.m(), k7.m());
        let xs = &mut st.xs.m()[nd..nd + nc];
        for i in 0..nc {
            xs[i] = xc[i] + h * A21 * k1[i];
        }
        deriv(sys, t0 + C2 * h, st.xs.s(), u, k2, stats)?;
        let xs = &mut st.xs.m()[nd..nd + nc];
        for i in 0..nc {
            xs[i] = xc[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        deriv(sys, t0 + C3 * h, st.xs.s(), u, k3, stats)?;
        let xs = &mut st.xs.m()[nd..nd + nc];
        for i in 0..nc {
            xs[i] = xc[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        deriv(sys, t0 + C4 * h, st.xs.s(), u, k4, stats)?;
        let xs = &mut st.xs.m()[nd..nd + nc];
        for i in 0..nc {
            xs[i] = xc[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        deriv(sys, t0 + C5 * h, st.xs.s(), u, k5, stats)?;
        let xs = &mut st.xs.m()[nd..nd + nc];
        for i in 0..nc {
            xs[i] =
                xc[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        let t1 = if last { t_end } else { t0 + h };
        deriv(sys, t1, st.xs.s(), u, k6, stats)?;
        let xn = &mut st.xn.m()[nd..nd + nc];
        for i in 0..nc {
            xn[i] =
                xc[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        deriv(sys, t1, st.xn.s(), u, k7, stats)?;
        let err = st.err.m();
        for i in 0..nc {
            err[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        let xn = &st.xn.s()[nd..nd + nc];
        let err = err_norm(&st.err.s()[..nc], xc, xn, opts.rtol, opts.atol);
        if !err.is_finite() {
            nan_seen = true;
            ws.reject_step(h * 0.1, stats);
            continue;
        }
        // Hairer's PI controller, fac11 = err^expo1 and fac = fac11 / facold^beta / safe, in
        // logarithms: one ln and one exp per step instead of two powf (ln 0 = -inf gives
        // fac11 = 0, as powf does).
        let ln_err = err.ln();
        if err <= 1.0 {
            let fac = ((expo1 * ln_err - beta * ws.ln_facold).exp() / safe).clamp(facc2, facc1);
            let hnew = h / fac;
            if err >= FACOLD0 {
                ws.facold = err;
                ws.ln_facold = ln_err;
            } else {
                ws.facold = FACOLD0;
                ws.ln_facold = FACOLD0.ln();
            }
            if ws.need_dense {
                // Dense output (Hairer's contd5), converted to monomials in theta.
                for i in 0..nc {
                    let ydiff = xn[i] - xc[i];
                    let bspl = h * k1[i] - ydiff;
                    let r1 = xc[i];
                    let r2 = ydiff;
                    let r3 = bspl;
                    let r4 = ydiff - h * k7[i] - bspl;
                    let r5 = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                    let c = &mut ws.dense[i * COEFFS..(i + 1) * COEFFS];
                    c[0] = r1;
                    c[1] = r2 + r3;
                    c[2] = r4 + r5 - r3;
                    c[3] = -(r4 + 2.0 * r5);
                    c[4] = r5;
                    c[5..].fill(0.0);
                }
            }
            ws.accept_step(h, hnew, last, opts.max_step, stats);
            ws.f1_valid = true;
            return Ok(Accepted { t1 });
        }
        let fac11 = (expo1 * ln_err).exp();
        ws.reject_step(h / (fac11 / safe).min(facc1), stats);
    }
}

/// Writes cubic Hermite coefficients for `x_c` on a step of size `h` from `(x0, f0)` to `(x1, f1)`.
fn hermite(dense: &mut [f64], h: f64, x0: &[f64], f0: &[f64], x1: &[f64], f1: &[f64]) {
    for i in 0..x0.len() {
        let c = &mut dense[i * COEFFS..(i + 1) * COEFFS];
        let d = x1[i] - x0[i];
        c[0] = x0[i];
        c[1] = h * f0[i];
        c[2] = 3.0 * d - h * (2.0 * f0[i] + f1[i]);
        c[3] = -2.0 * d + h * (f0[i] + f1[i]);
        c[4..].fill(0.0);
    }
}

#[allow(clippy::too_many_arguments)]
fn fixed<S: System + ?Sized>(
    sys: &S,
    ws: &mut Workspace,
    t0: f64,
    t_end: f64,
    x: &[f64],
    u: &[f64],
    stats: &mut Stats,
    h_fixed: f64,
    rk4: bool,
) -> Result<Accepted> {
    let nc = ws.nc;
    let nd = x.len() - nc;
    let xc = &x[nd..];
    let (h, t1) = if t0 + h_fixed * (1.0 + 1e-9) >= t_end {
        (t_end - t0, t_end)
    } else {
        (h_fixed, t0 + h_fixed)
    };
    let (k1, rest) = ws.k.split_at_mut(nc);
    let (k2, rest) = rest.split_at_mut(nc);
    let (k3, rest) = rest.split_at_mut(nc);
    let (k4, rest) = rest.split_at_mut(nc);
    let (_, rest) = rest.split_at_mut(nc);
    let (_, k7) = rest.split_at_mut(nc);
    let xs = &mut ws.xs;
    let xn = &mut ws.x_new;
    if rk4 {
        for i in 0..nc {
            xs[nd + i] = xc[i] + 0.5 * h * k1[i];
        }
        deriv(sys, t0 + 0.5 * h, xs, u, k2, stats)?;
        for i in 0..nc {
            xs[nd + i] = xc[i] + 0.5 * h * k2[i];
        }
        deriv(sys, t0 + 0.5 * h, xs, u, k3, stats)?;
        for i in 0..nc {
            xs[nd + i] = xc[i] + h * k3[i];
        }
        deriv(sys, t1, xs, u, k4, stats)?;
        for i in 0..nc {
            xn[nd + i] = xc[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    } else {
        for i in 0..nc {
            xn[nd + i] = xc[i] + h * k1[i];
        }
    }
    deriv(sys, t1, xn, u, k7, stats)?;
    check_finite(sys.name(), t1, "state", &xn[nd..]).map_err(|e| name_state(sys, e, nd))?;
    check_finite(sys.name(), t1, "derivative", k7).map_err(|e| name_state(sys, e, nd))?;
    hermite(&mut ws.dense, h, xc, k1, &xn[nd..], k7);
    ws.f1_valid = true;
    stats.steps += 1;
    Ok(Accepted { t1 })
}

// SDIRK4 (Hairer & Wanner, Solving ODEs II, Table IV.6.5): L-stable, stiffly accurate,
// gamma = 1/4, with an embedded third-order solution.
const SG: f64 = 0.25;
const SC: [f64; 5] = [0.25, 0.75, 11.0 / 20.0, 0.5, 1.0];
const SA: [[f64; 5]; 5] = [
    [0.25, 0.0, 0.0, 0.0, 0.0],
    [0.5, 0.25, 0.0, 0.0, 0.0],
    [17.0 / 50.0, -1.0 / 25.0, 0.25, 0.0, 0.0],
    [371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.25, 0.0],
    [25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0, 0.25],
];
const SBHAT: [f64; 5] = [59.0 / 48.0, -17.0 / 96.0, 225.0 / 32.0, -85.0 / 12.0, 0.0];

/// Tableau access for tests of the order conditions.
#[cfg(test)]
pub(crate) fn sdirk_tableau() -> ([f64; 5], [[f64; 5]; 5], [f64; 5]) {
    (SC, SA, SBHAT)
}

#[allow(clippy::too_many_arguments)]
fn sdirk4<S: System + ?Sized>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    t0: f64,
    t_end: f64,
    x: &[f64],
    u: &[f64],
    stats: &mut Stats,
) -> Result<Accepted> {
    let nc = ws.nc;
    let n = x.len();
    let nd = n - nc;
    let xc = &x[nd..];
    if ws.h <= 0.0 {
        ws.h = if opts.initial_step > 0.0 {
            opts.initial_step
        } else {
            initial_step(sys, opts, ws, t0, x, u, stats, 4.0)?
        };
    }
    let mut sw = ws.sdirk.take().expect("SDIRK workspace");
    // Jacobian df/dx_c at (t0, x): the system's own, or forward differences.
    stats.jacobian_evaluations += 1;
    if sw.dfdu.len() != nc * u.len() {
        sw.dfdu = vec![0.0; nc * u.len()];
    }
    let provided = sys.dynamics_jacobian(t0, x, u, &mut sw.dfdx_full, &mut sw.dfdu)?;
    if provided {
        for c in 0..nc {
            for r in 0..nc {
                sw.jac[(r, c)] = sw.dfdx_full[(nd + c) * nc + r];
            }
        }
    } else {
        ws.xs.copy_from_slice(x);
        let mut fp = vec![0.0; nc];
        for c in 0..nc {
            let xi = x[nd + c];
            let dh = f64::EPSILON.sqrt() * xi.abs().max(1e-5).max(opts.atol);
            ws.xs[nd + c] = xi + dh;
            deriv(sys, t0, &ws.xs, u, &mut fp, stats)?;
            ws.xs[nd + c] = xi;
            for r in 0..nc {
                sw.jac[(r, c)] = (fp[r] - ws.k[r]) / dh;
            }
        }
    }
    let result = sdirk_attempts(sys, opts, ws, &mut sw, t0, t_end, u, stats, nd, xc);
    ws.sdirk = Some(sw);
    result
}

#[allow(clippy::too_many_arguments)]
fn sdirk_attempts<S: System + ?Sized>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    sw: &mut SdirkWork,
    t0: f64,
    t_end: f64,
    u: &[f64],
    stats: &mut Stats,
    nd: usize,
    xc: &[f64],
) -> Result<Accepted> {
    let nc = ws.nc;
    let mut nan_seen = false;
    loop {
        let (h, last) = ws.propose_step(sys.name(), opts, t0, t_end, nan_seen)?;
        let m = nalgebra::DMatrix::<f64>::identity(nc, nc) - &sw.jac * (h * SG);
        stats.factorizations += 1;
        let lu = m.lu();
        let mut converged = true;
        // Stage derivatives go to k[s*nc..]; stage 0 reuses k1 = f(t0, x0) only as predictor.
        let mut kst = vec![0.0; 5 * nc];
        'stages: for s in 0..5 {
            // Predictor: z_s = h * c_s * f0.
            for i in 0..nc {
                sw.z[s * nc + i] = h * SC[s] * ws.k[i];
            }
            let ts = t0 + SC[s] * h;
            let mut prev_norm = f64::INFINITY;
            let mut ok = false;
            for _iter in 0..8 {
                for i in 0..nc {
                    ws.xs[nd + i] = xc[i] + sw.z[s * nc + i];
                }
                let fs = &mut ws.err;
                deriv(sys, ts, &ws.xs, u, fs, stats)?;
                if fs.iter().any(|v| !v.is_finite()) {
                    nan_seen = true;
                    converged = false;
                    break 'stages;
                }
                for i in 0..nc {
                    let mut acc = 0.0;
                    for (j, a) in SA[s].iter().enumerate().take(s) {
                        acc += a * kst[j * nc + i];
                    }
                    sw.rhs[i] = -(sw.z[s * nc + i] - h * SG * fs[i] - h * acc);
                }
                if !lu.solve_mut(&mut sw.rhs) {
                    converged = false;
                    break 'stages;
                }
                let mut nrm = 0.0;
                for i in 0..nc {
                    sw.z[s * nc + i] += sw.rhs[i];
                    let sk = opts.atol + opts.rtol * xc[i].abs();
                    nrm += (sw.rhs[i] / sk).powi(2);
                }
                let nrm = (nrm / nc as f64).sqrt();
                if nrm <= 1e-2 || (nrm < 1.0 && nrm * nrm / (prev_norm - nrm).max(1e-300) <= 1e-2) {
                    ok = true;
                    break;
                }
                if nrm > 2.0 * prev_norm && prev_norm.is_finite() {
                    break;
                }
                prev_norm = nrm;
            }
            if !ok {
                converged = false;
                break;
            }
            // k_s from the stage equation (exact at convergence).
            for i in 0..nc {
                let mut acc = 0.0;
                for (j, a) in SA[s].iter().enumerate().take(s) {
                    acc += a * kst[j * nc + i];
                }
                kst[s * nc + i] = (sw.z[s * nc + i] / h - acc) / SG;
            }
        }
        if !converged {
            ws.reject_step(h * 0.5, stats);
            continue;
        }
        let xn = &mut ws.x_new;
        for i in 0..nc {
            xn[nd + i] = xc[i] + sw.z[4 * nc + i];
            let mut e = 0.0;
            for j in 0..5 {
                e += (SA[4][j] - SBHAT[j]) * kst[j * nc + i];
            }
            sw.rhs[i] = h * e;
        }
        lu.solve_mut(&mut sw.rhs);
        for i in 0..nc {
            ws.err[i] = sw.rhs[i];
        }
        let err = err_norm(&ws.err, xc, &xn[nd..], opts.rtol, opts.atol);
        if !err.is_finite() {
            nan_seen = true;
            ws.reject_step(h * 0.1, stats);
            continue;
        }
        let fac = (0.9 * err.max(1e-10).powf(-0.25)).clamp(0.2, 5.0);
        if err <= 1.0 {
            let t1 = if last { t_end } else { t0 + h };
            let (k1, rest) = ws.k.split_at_mut(nc);
            let k7 = &mut rest[5 * nc..6 * nc];
            k7.copy_from_slice(&kst[4 * nc..5 * nc]);
            hermite(&mut ws.dense, h, xc, k1, &xn[nd..], k7);
            ws.f1_valid = false;
            ws.accept_step(h, h * fac, last, opts.max_step, stats);
            return Ok(Accepted { t1 });
        }
        ws.reject_step(h * fac, stats);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sdirk_order_conditions() {
        let (c, a, bh) = sdirk_tableau();
        let b = a[4];
        let dot = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(x, y)| x * y).sum::<f64>();
        for (s, row) in a.iter().enumerate() {
            assert!(
                (row.iter().sum::<f64>() - c[s]).abs() < 1e-14,
                "row {s} sums to c"
            );
        }
        let c2: Vec<f64> = c.iter().map(|v| v * v).collect();
        let c3: Vec<f64> = c.iter().map(|v| v * v * v).collect();
        let ac: Vec<f64> = a.iter().map(|r| dot(r, &c)).collect();
        let ac2: Vec<f64> = a.iter().map(|r| dot(r, &c2)).collect();
        let aac: Vec<f64> = a.iter().map(|r| dot(r, &ac)).collect();
        let cac: Vec<f64> = c.iter().zip(&ac).map(|(x, y)| x * y).collect();
        for (w, order) in [(&b, 4), (&bh, 3)] {
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
            assert!((dot(w, &c) - 0.5).abs() < 1e-13);
            assert!((dot(w, &c2) - 1.0 / 3.0).abs() < 1e-13);
            assert!((dot(w, &ac) - 1.0 / 6.0).abs() < 1e-13);
            if order == 4 {
                assert!((dot(w, &c3) - 0.25).abs() < 1e-13);
                assert!((dot(w, &cac) - 0.125).abs() < 1e-13);
                assert!((dot(w, &ac2) - 1.0 / 12.0).abs() < 1e-13);
                assert!((dot(w, &aac) - 1.0 / 24.0).abs() < 1e-13);
            }
        }
    }
}
