//! Dormand-Prince 8(5,3): Hairer's DOP853 (Hairer, Norsett & Wanner, Solving Ordinary
//! Differential Equations I, 2nd ed., section II.10), with its error estimate and its
//! 7th-order continuous extension.
//!
//! The coefficients are the method's published ones (Dormand & Prince 1980; Hairer's DOP853).
//! They are checked against the order conditions in the tests below. They are kept with
//! all the digits published (more than an f64 holds), hence the lint allowance.
#![allow(clippy::excessive_precision)]

use super::options::{SimulationOptions, Stats};
use super::workspace::{deriv, initial_step, Accepted, Workspace};
use crate::error::Result;
use crate::framework::System;
use crate::trajectory::COEFFS;

const C2: f64 = 0.526001519587677318785587544488e-1;
const C3: f64 = 0.789002279381515978178381316732e-1;
const C4: f64 = 0.118350341907227396726757197510;
const C5: f64 = 0.281649658092772603273242802490;
const C6: f64 = 1.0 / 3.0;
const C7: f64 = 0.25;
const C8: f64 = 4.0 / 13.0;
const C9: f64 = 127.0 / 195.0;
const C10: f64 = 0.6;
const C11: f64 = 6.0 / 7.0;
const C14: f64 = 0.1;
const C15: f64 = 0.2;
const C16: f64 = 7.0 / 9.0;

const B1: f64 = 5.42937341165687622380535766363e-2;
const B6: f64 = 4.45031289275240888144113950566;
const B7: f64 = 1.89151789931450038304281599044;
const B8: f64 = -5.8012039600105847814672114227;
const B9: f64 = 3.1116436695781989440891606237e-1;
const B10: f64 = -1.52160949662516078556178806805e-1;
const B11: f64 = 2.01365400804030348374776537501e-1;
const B12: f64 = 4.47106157277725905176885569043e-2;

const BHH1: f64 = 0.244094488188976377952755905512;
const BHH2: f64 = 0.733846688281611857341361741547;
const BHH3: f64 = 0.220588235294117647058823529412e-1;

const ER1: f64 = 0.1312004499419488073250102996e-1;
const ER6: f64 = -0.1225156446376204440720569753e1;
const ER7: f64 = -0.4957589496572501915214079952;
const ER8: f64 = 0.1664377182454986536961530415e1;
const ER9: f64 = -0.3503288487499736816886487290;
const ER10: f64 = 0.3341791187130174790297318841;
const ER11: f64 = 0.8192320648511571246570742613e-1;
const ER12: f64 = -0.2235530786388629525884427845e-1;

const A21: f64 = 5.26001519587677318785587544488e-2;
const A31: f64 = 1.97250569845378994544595329183e-2;
const A32: f64 = 5.91751709536136983633785987549e-2;
const A41: f64 = 2.95875854768068491816892993775e-2;
const A43: f64 = 8.87627564304205475450678981324e-2;
const A51: f64 = 2.41365134159266685502369798665e-1;
const A53: f64 = -8.84549479328286085344864962717e-1;
const A54: f64 = 9.24834003261792003115737966543e-1;
const A61: f64 = 3.7037037037037037037037037037e-2;
const A64: f64 = 1.70828608729473871279604482173e-1;
const A65: f64 = 1.25467687566822425016691814123e-1;
const A71: f64 = 3.7109375e-2;
const A74: f64 = 1.70252211019544039314978060272e-1;
const A75: f64 = 6.02165389804559606850219397283e-2;
const A76: f64 = -1.7578125e-2;
const A81: f64 = 3.70920001185047927108779319836e-2;
const A84: f64 = 1.70383925712239993810214054705e-1;
const A85: f64 = 1.07262030446373284651809199168e-1;
const A86: f64 = -1.53194377486244017527936158236e-2;
const A87: f64 = 8.27378916381402288758473766002e-3;
const A91: f64 = 6.24110958716075717114429577812e-1;
const A94: f64 = -3.36089262944694129406857109825;
const A95: f64 = -8.68219346841726006818189891453e-1;
const A96: f64 = 2.75920996994467083049415600797e1;
const A97: f64 = 2.01540675504778934086186788979e1;
const A98: f64 = -4.34898841810699588477366255144e1;
const A101: f64 = 4.77662536438264365890433908527e-1;
const A104: f64 = -2.48811461997166764192642586468;
const A105: f64 = -5.90290826836842996371446475743e-1;
const A106: f64 = 2.12300514481811942347288949897e1;
const A107: f64 = 1.52792336328824235832596922938e1;
const A108: f64 = -3.32882109689848629194453265587e1;
const A109: f64 = -2.03312017085086261358222928593e-2;
const A111: f64 = -9.3714243008598732571704021658e-1;
const A114: f64 = 5.18637242884406370830023853209;
const A115: f64 = 1.09143734899672957818500254654;
const A116: f64 = -8.14978701074692612513997267357;
const A117: f64 = -1.85200656599969598641566180701e1;
const A118: f64 = 2.27394870993505042818970056734e1;
const A119: f64 = 2.49360555267965238987089396762;
const A1110: f64 = -3.0467644718982195003823669022;
const A121: f64 = 2.27331014751653820792359768449;
const A124: f64 = -1.05344954667372501984066689879e1;
const A125: f64 = -2.00087205822486249909675718444;
const A126: f64 = -1.79589318631187989172765950534e1;
const A127: f64 = 2.79488845294199600508499808837e1;
const A128: f64 = -2.85899827713502369474065508674;
const A129: f64 = -8.87285693353062954433549289258;
const A1210: f64 = 1.23605671757943030647266201528e1;
const A1211: f64 = 6.43392746015763530355970484046e-1;
const A141: f64 = 5.61675022830479523392909219681e-2;
const A147: f64 = 2.53500210216624811088794765333e-1;
const A148: f64 = -2.46239037470802489917441475441e-1;
const A149: f64 = -1.24191423263816360469010140626e-1;
const A1410: f64 = 1.5329179827876569731206322685e-1;
const A1411: f64 = 8.20105229563468988491666602057e-3;
const A1412: f64 = 7.56789766054569976138603589584e-3;
const A1413: f64 = -8.298e-3;
const A151: f64 = 3.18346481635021405060768473261e-2;
const A156: f64 = 2.83009096723667755288322961402e-2;
const A157: f64 = 5.35419883074385676223797384372e-2;
const A158: f64 = -5.49237485713909884646569340306e-2;
const A1511: f64 = -1.08347328697249322858509316994e-4;
const A1512: f64 = 3.82571090835658412954920192323e-4;
const A1513: f64 = -3.40465008687404560802977114492e-4;
const A1514: f64 = 1.41312443674632500278074618366e-1;
const A161: f64 = -4.28896301583791923408573538692e-1;
const A166: f64 = -4.69762141536116384314449447206;
const A167: f64 = 7.68342119606259904184240953878;
const A168: f64 = 4.06898981839711007970213554331;
const A169: f64 = 3.56727187455281109270669543021e-1;
const A1613: f64 = -1.39902416515901462129418009734e-3;
const A1614: f64 = 2.9475147891527723389556272149;
const A1615: f64 = -9.15095847217987001081870187138;

/// Dense-output weights: rows 4-7 (`d4j .. d7j`) over stages 1, 6..16.
const D: [[f64; 12]; 4] = [
    [
        -0.84289382761090128651353491142e1,
        0.56671495351937776962531783590,
        -0.30689499459498916912797304727e1,
        0.23846676565120698287728149680e1,
        0.21170345824450282767155149946e1,
        -0.87139158377797299206789907490,
        0.22404374302607882758541771650e1,
        0.63157877876946881815570249290,
        -0.88990336451333310820698117400e-1,
        0.18148505520854727256656404962e2,
        -0.91946323924783554000451984436e1,
        -0.44360363875948939664310572000e1,
    ],
    [
        0.10427508642579134603413151009e2,
        0.24228349177525818288430175319e3,
        0.16520045171727028198505394887e3,
        -0.37454675472269020279518312152e3,
        -0.22113666853125306036270938578e2,
        0.77334326684722638389603898808e1,
        -0.30674084731089398182061213626e2,
        -0.93321305264302278729567221706e1,
        0.15697238121770843886131091075e2,
        -0.31139403219565177677282850411e2,
        -0.93529243588444783865713862664e1,
        0.35816841486394083752465898540e2,
    ],
    [
        0.19985053242002433820987653617e2,
        -0.38703730874935176555105901742e3,
        -0.18917813819516756882830838328e3,
        0.52780815920542364900561016686e3,
        -0.11573902539959630126141871134e2,
        0.68812326946963000169666922661e1,
        -0.10006050966910838403183860980e1,
        0.77771377980534432092869265740,
        -0.27782057523535084065932004339e1,
        -0.60196695231264120758267380846e2,
        0.84320405506677161018159903784e2,
        0.11992291136182789328035130030e2,
    ],
    [
        -0.25693933462703749003312586129e2,
        -0.15418974869023643374053993627e3,
        -0.23152937917604549567536039109e3,
        0.35763911791061412378285349910e3,
        0.93405324183624310003907691704e2,
        -0.37458323136451633156875139351e2,
        0.10409964950896230045147246184e3,
        0.29840293426660503123344363579e2,
        -0.43533456590011143754432175058e2,
        0.96324553959188282948394950600e2,
        -0.39177261675615439165231486172e2,
        -0.14972683625798562581422125276e3,
    ],
];

/// One stage state: `xs[nd..] = xc + h * sum(a_j k_j)` over the given stages (0-based).
#[inline(always)]
fn stage(
    xs: &mut [f64],
    nd: usize,
    xc: &[f64],
    h: f64,
    k: &[f64],
    nc: usize,
    terms: &[(usize, f64)],
) {
    for i in 0..nc {
        let mut s = 0.0;
        for &(j, a) in terms {
            s += a * k[j * nc + i];
        }
        xs[nd + i] = xc[i] + h * s;
    }
}

/// One accepted DOP853 step from `(t0, x)` towards `t_end`.
#[allow(clippy::too_many_arguments)]
pub(super) fn step<S: System + ?Sized>(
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
    let xc = &x[nd..];
    if ws.h <= 0.0 {
        ws.h = if opts.initial_step > 0.0 {
            opts.initial_step
        } else {
            initial_step(sys, opts, ws, t0, x, u, stats, 8.0)?
        };
    }
    if ws.k853.len() != 16 * nc {
        ws.k853 = vec![0.0; 16 * nc];
    }
    let mut k = std::mem::take(&mut ws.k853);
    k[..nc].copy_from_slice(&ws.k[..nc]);
    let r = attempts(sys, opts, ws, &mut k, t0, t_end, x, xc, nd, u, stats);
    if r.is_ok() {
        // FSAL: f(t1, x1) is stage 13.
        ws.k[6 * nc..7 * nc].copy_from_slice(&k[12 * nc..13 * nc]);
    }
    ws.k853 = k;
    r
}

#[allow(clippy::too_many_arguments)]
fn attempts<S: System + ?Sized>(
    sys: &S,
    opts: &SimulationOptions,
    ws: &mut Workspace,
    k: &mut [f64],
    t0: f64,
    t_end: f64,
    x: &[f64],
    xc: &[f64],
    nd: usize,
    u: &[f64],
    stats: &mut Stats,
) -> Result<Accepted> {
    let nc = ws.nc;
    let (safe, facc1, facc2) = (0.9, 1.0 / 0.333, 1.0 / 6.0);
    let expo1 = 1.0 / 8.0;
    let mut nan_seen = false;
    ws.xs[..nd].copy_from_slice(&x[..nd]);
    ws.x_new[..nd].copy_from_slice(&x[..nd]);
    loop {
        let (h, last) = ws.propose_step(sys.name(), opts, t0, t_end, nan_seen)?;
        let t1 = if last { t_end } else { t0 + h };
        let stages: [(f64, &[(usize, f64)]); 11] = [
            (C2, &[(0, A21)]),
            (C3, &[(0, A31), (1, A32)]),
            (C4, &[(0, A41), (2, A43)]),
            (C5, &[(0, A51), (2, A53), (3, A54)]),
            (C6, &[(0, A61), (3, A64), (4, A65)]),
            (C7, &[(0, A71), (3, A74), (4, A75), (5, A76)]),
            (C8, &[(0, A81), (3, A84), (4, A85), (5, A86), (6, A87)]),
            (
                C9,
                &[(0, A91), (3, A94), (4, A95), (5, A96), (6, A97), (7, A98)],
            ),
            (
                C10,
                &[
                    (0, A101),
                    (3, A104),
                    (4, A105),
                    (5, A106),
                    (6, A107),
                    (7, A108),
                    (8, A109),
                ],
            ),
            (
                C11,
                &[
                    (0, A111),
                    (3, A114),
                    (4, A115),
                    (5, A116),
                    (6, A117),
                    (7, A118),
                    (8, A119),
                    (9, A1110),
                ],
            ),
            (
                1.0,
                &[
                    (0, A121),
                    (3, A124),
                    (4, A125),
                    (5, A126),
                    (6, A127),
                    (7, A128),
                    (8, A129),
                    (9, A1210),
                    (10, A1211),
                ],
            ),
        ];
        for (s, (c, terms)) in stages.iter().enumerate() {
            stage(&mut ws.xs, nd, xc, h, k, nc, terms);
            let ts = if s == 10 { t1 } else { t0 + c * h };
            let (_, rest) = k.split_at_mut((s + 1) * nc);
            deriv(sys, ts, &ws.xs, u, &mut rest[..nc], stats)?;
        }
        // The 8th-order solution and the two embedded error estimates (Hairer's: `e5` from the
        // ER weights, `e3` from the BHH ones; the combination keeps the estimate of order 8).
        let b: [(usize, f64); 8] = [
            (0, B1),
            (5, B6),
            (6, B7),
            (7, B8),
            (8, B9),
            (9, B10),
            (10, B11),
            (11, B12),
        ];
        stage(&mut ws.x_new, nd, xc, h, k, nc, &b);
        let (mut e5, mut e3) = (0.0, 0.0);
        for i in 0..nc {
            let mut bk = 0.0;
            for &(j, w) in &b {
                bk += w * k[j * nc + i];
            }
            let d3 = bk - BHH1 * k[i] - BHH2 * k[8 * nc + i] - BHH3 * k[11 * nc + i];
            let d5 = ER1 * k[i]
                + ER6 * k[5 * nc + i]
                + ER7 * k[6 * nc + i]
                + ER8 * k[7 * nc + i]
                + ER9 * k[8 * nc + i]
                + ER10 * k[9 * nc + i]
                + ER11 * k[10 * nc + i]
                + ER12 * k[11 * nc + i];
            let sk = opts.atol + opts.rtol * xc[i].abs().max(ws.x_new[nd + i].abs());
            e5 += (d5 / sk).powi(2);
            e3 += (d3 / sk).powi(2);
        }
        let deno = if e5 + 0.01 * e3 > 0.0 {
            e5 + 0.01 * e3
        } else {
            1.0
        };
        let err = h.abs() * e5 * (1.0 / (nc as f64 * deno)).sqrt();
        if !err.is_finite() {
            nan_seen = true;
            ws.reject_step(h * 0.1, stats);
            continue;
        }
        let fac11 = err.powf(expo1);
        if err <= 1.0 {
            // Stage 13: f(t1, x1), the next step's first stage.
            {
                let (_, rest) = k.split_at_mut(12 * nc);
                deriv(sys, t1, &ws.x_new, u, &mut rest[..nc], stats)?;
            }
            let hnew = h / (fac11 / safe).clamp(facc2, facc1);
            if ws.need_dense {
                dense(sys, ws, k, t0, h, xc, nd, u, stats)?;
            }
            ws.accept_step(h, hnew, last, opts.max_step, stats);
            ws.f1_valid = true;
            return Ok(Accepted { t1 });
        }
        ws.reject_step(h / (fac11 / safe).min(facc1), stats);
    }
}

/// The 7th-order continuous extension (three more stages), as monomials in theta.
#[allow(clippy::too_many_arguments)]
fn dense<S: System + ?Sized>(
    sys: &S,
    ws: &mut Workspace,
    k: &mut [f64],
    t0: f64,
    h: f64,
    xc: &[f64],
    nd: usize,
    u: &[f64],
    stats: &mut Stats,
) -> Result<()> {
    let nc = ws.nc;
    let extra: [(f64, &[(usize, f64)]); 3] = [
        (
            C14,
            &[
                (0, A141),
                (6, A147),
                (7, A148),
                (8, A149),
                (9, A1410),
                (10, A1411),
                (11, A1412),
                (12, A1413),
            ],
        ),
        (
            C15,
            &[
                (0, A151),
                (5, A156),
                (6, A157),
                (7, A158),
                (10, A1511),
                (11, A1512),
                (12, A1513),
                (13, A1514),
            ],
        ),
        (
            C16,
            &[
                (0, A161),
                (5, A166),
                (6, A167),
                (7, A168),
                (8, A169),
                (12, A1613),
                (13, A1614),
                (14, A1615),
            ],
        ),
    ];
    for (s, (c, terms)) in extra.iter().enumerate() {
        stage(&mut ws.xs, nd, xc, h, k, nc, terms);
        let (_, rest) = k.split_at_mut((13 + s) * nc);
        deriv(sys, t0 + c * h, &ws.xs, u, &mut rest[..nc], stats)?;
    }
    // Stages entering the d-rows: 1, 6..16 (0-based 0, 5..15).
    const IDX: [usize; 12] = [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];
    for i in 0..nc {
        let x1 = ws.x_new[nd + i];
        let ydiff = x1 - xc[i];
        let bspl = h * k[i] - ydiff;
        let r1 = xc[i];
        let r2 = ydiff;
        let r3 = bspl;
        let r4 = ydiff - h * k[12 * nc + i] - bspl;
        let mut r = [0.0; 4];
        for (row, d) in D.iter().enumerate() {
            let mut s = 0.0;
            for (w, &j) in d.iter().zip(&IDX) {
                s += w * k[j * nc + i];
            }
            r[row] = h * s;
        }
        let [r5, r6, r7, r8] = r;
        // y = r1 + th (r2 + th1 (r3 + th (r4 + th1 (r5 + th (r6 + th1 (r7 + th r8)))))),
        // th1 = 1 - th, expanded into powers of th.
        let c = &mut ws.dense[i * COEFFS..(i + 1) * COEFFS];
        c[0] = r1;
        c[1] = r2 + r3;
        c[2] = -r3 + r4 + r5;
        c[3] = -r4 - 2.0 * r5 + r6 + r7;
        c[4] = r5 - 2.0 * r6 - 3.0 * r7 + r8;
        c[5] = r6 + 3.0 * r7 - 3.0 * r8;
        c[6] = -r7 + 3.0 * r8;
        c[7] = -r8;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of A (0-based stage -> [(j, a_ij)]) and c for the 12 main stages.
    fn tableau() -> (Vec<f64>, Vec<Vec<(usize, f64)>>) {
        let c = vec![0.0, C2, C3, C4, C5, C6, C7, C8, C9, C10, C11, 1.0];
        let a: Vec<Vec<(usize, f64)>> = vec![
            vec![],
            vec![(0, A21)],
            vec![(0, A31), (1, A32)],
            vec![(0, A41), (2, A43)],
            vec![(0, A51), (2, A53), (3, A54)],
            vec![(0, A61), (3, A64), (4, A65)],
            vec![(0, A71), (3, A74), (4, A75), (5, A76)],
            vec![(0, A81), (3, A84), (4, A85), (5, A86), (6, A87)],
            vec![(0, A91), (3, A94), (4, A95), (5, A96), (6, A97), (7, A98)],
            vec![
                (0, A101),
                (3, A104),
                (4, A105),
                (5, A106),
                (6, A107),
                (7, A108),
                (8, A109),
            ],
            vec![
                (0, A111),
                (3, A114),
                (4, A115),
                (5, A116),
                (6, A117),
                (7, A118),
                (8, A119),
                (9, A1110),
            ],
            vec![
                (0, A121),
                (3, A124),
                (4, A125),
                (5, A126),
                (6, A127),
                (7, A128),
                (8, A129),
                (9, A1210),
                (10, A1211),
            ],
        ];
        (c, a)
    }

    #[test]
    fn rows_sum_to_c_and_weights_satisfy_quadrature_conditions() {
        let (c, a) = tableau();
        for (i, row) in a.iter().enumerate() {
            let s: f64 = row.iter().map(|(_, v)| v).sum();
            assert!((s - c[i]).abs() < 1e-14, "row {i}: {s} vs {}", c[i]);
        }
        let b = [B1, 0.0, 0.0, 0.0, 0.0, B6, B7, B8, B9, B10, B11, B12];
        // sum b_i c_i^(q-1) = 1/q for q = 1..8 (the bushy-tree conditions of order 8).
        for q in 1..=8 {
            let s: f64 = b.iter().zip(&c).map(|(bi, ci)| bi * ci.powi(q - 1)).sum();
            assert!(
                (s - 1.0 / q as f64).abs() < 1e-13,
                "order condition q = {q}: {s}"
            );
        }
        // sum b_i a_ij c_j = 1/6 and sum b_i c_i a_ij c_j = 1/8.
        let ac: Vec<f64> = a
            .iter()
            .map(|row| row.iter().map(|&(j, v)| v * c[j]).sum())
            .collect();
        let s: f64 = b.iter().zip(&ac).map(|(bi, x)| bi * x).sum();
        assert!((s - 1.0 / 6.0).abs() < 1e-13, "{s}");
        let s: f64 = b
            .iter()
            .zip(&ac)
            .zip(&c)
            .map(|((bi, x), ci)| bi * x * ci)
            .sum();
        assert!((s - 1.0 / 8.0).abs() < 1e-13, "{s}");
        // The extra dense stages are consistent too.
        for (ci, row) in [
            (
                C14,
                vec![A141, A147, A148, A149, A1410, A1411, A1412, A1413],
            ),
            (
                C15,
                vec![A151, A156, A157, A158, A1511, A1512, A1513, A1514],
            ),
            (C16, vec![A161, A166, A167, A168, A169, A1613, A1614, A1615]),
        ] {
            let s: f64 = row.iter().sum();
            assert!((s - ci).abs() < 1e-13, "{s} vs {ci}");
        }
        // The 5th-order embedded weights (b - e5 with bhh) and the 3rd-order estimate: the
        // error-estimator rows annihilate constants.
        let er: f64 = [ER1, ER6, ER7, ER8, ER9, ER10, ER11, ER12].iter().sum();
        assert!(er.abs() < 1e-13, "{er}");
        assert!((BHH1 + BHH2 + BHH3 - 1.0).abs() < 1e-13);
    }
}
