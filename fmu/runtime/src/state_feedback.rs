//! Time-varying state-feedback controllers from a [`StateFeedbackModel`], and trajectories
//! as data ([`TrajectoryModel`]) both ways.

use drake_core::controllers::StateFeedback;
use drake_core::trajectory::{Trajectory, COEFFS};
use drake_core::{Frame, System};

use crate::build::At;
use crate::error::Result;
use crate::model::{StateFeedbackModel, TrajectoryModel};

impl TrajectoryModel {
    /// `tr` as data: every piece, with each element's coefficients up to its last nonzero
    /// one (at least one); the powers left out are 0, which Horner's rule evaluates to the
    /// same bits as the stored zeros.
    pub fn from_trajectory(tr: &Trajectory) -> Self {
        let n = tr.dim();
        let c = tr.coefficients();
        let coefficients = (0..tr.num_pieces())
            .map(|k| {
                (0..n)
                    .map(|i| {
                        let e = &c[(k * n + i) * COEFFS..(k * n + i + 1) * COEFFS];
                        let len = e.iter().rposition(|v| *v != 0.0).map_or(1, |p| p + 1);
                        e[..len].to_vec()
                    })
                    .collect()
            })
            .collect();
        TrajectoryModel {
            t0: tr.piece_starts().to_vec(),
            t1: tr.piece_ends().to_vec(),
            coefficients,
            segment_starts: tr.segment_starts().to_vec(),
        }
    }

    /// The trajectory in `frame` (whose dimension the pieces must have); errors name
    /// `key.part` at the line of `key` in the file behind `at`.
    pub fn to_trajectory(&self, frame: Frame, at: &At, key: &str) -> Result<Trajectory> {
        let n = frame.dim();
        let mut flat = Vec::with_capacity(self.coefficients.len() * n * COEFFS);
        for (k, piece) in self.coefficients.iter().enumerate() {
            if piece.len() != n {
                return Err(at.error_in(
                    key,
                    &format!("{key}.coefficients"),
                    format!(
                        "piece {k} has {} elements, expected {n} ({})",
                        piece.len(),
                        what(key)
                    ),
                ));
            }
            for (i, e) in piece.iter().enumerate() {
                if e.is_empty() || e.len() > COEFFS {
                    return Err(at.error_in(
                        key,
                        &format!("{key}.coefficients"),
                        format!(
                            "piece {k} element {i} has {} coefficients (1 to {COEFFS}: the powers 0, 1, ... of theta)",
                            e.len()
                        ),
                    ));
                }
                flat.extend_from_slice(e);
                flat.extend(std::iter::repeat_n(0.0, COEFFS - e.len()));
            }
        }
        if self.t0.is_empty() {
            return Err(at.error_in(key, &format!("{key}.t0"), "the trajectory has no pieces"));
        }
        Trajectory::from_parts(
            frame,
            self.t0.clone(),
            self.t1.clone(),
            flat,
            self.segment_starts.clone(),
        )
        .map_err(|e| {
            let msg = match e {
                drake_core::Error::InvalidArgument { message, .. } => message,
                other => other.to_string(),
            };
            // The core's message starts with the part's name (t0, t1, coefficients, ...).
            let part: String = msg
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            at.error_in(key, &format!("{key}.{part}"), msg)
        })
    }
}

fn what(key: &str) -> &'static str {
    match key {
        "K" => "m n: outputs times inputs",
        "x0" => "one per input",
        _ => "one per output",
    }
}

/// Builds the controller of `m` (named `name`); errors name the element of the file behind
/// `at`.
pub fn build(m: &StateFeedbackModel, name: &str, at: &At) -> Result<Box<dyn System>> {
    let (n, nu) = (m.inputs.len(), m.outputs.len());
    if n == 0 || nu == 0 {
        return Err(at.error(
            if n == 0 { "inputs" } else { "outputs" },
            "a state-feedback controller needs at least one input (state) and one output",
        ));
    }
    let input = Frame::new(format!("{name}_x"), m.inputs.clone());
    let output = Frame::new(format!("{name}_u"), m.outputs.clone());
    let k =
        m.k.to_trajectory(Frame::indexed("K", "K", n * nu), at, "K")?;
    let x0 = m.x0.to_trajectory(input.renamed("x0"), at, "x0")?;
    let u0 = m.u0.to_trajectory(output.renamed("u0"), at, "u0")?;
    let mut c = StateFeedback::time_varying(name, k, x0, u0)
        .and_then(|c| c.with_frames(input, output))
        .map_err(|e| at.error("K", e.to_string()))?;
    if let Some(l) = &m.input_limits {
        for (key, v) in [("min", &l.min), ("max", &l.max)] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(at.error_in(
                    "input_limits",
                    &format!("input_limits.{key}"),
                    format!("{key}[{i}] = {} is not finite", v[i]),
                ));
            }
        }
        c = c
            .with_input_limits(l.min.clone(), l.max.clone())
            .map_err(|e| at.error("input_limits", e.to_string()))?;
    }
    if let Some(h) = m.sample_time {
        if !(h.is_finite() && h > 0.0) {
            return Err(at.error(
                "sample_time",
                format!("sample_time = {h}: need a finite period > 0 (s)"),
            ));
        }
        c = c
            .sampled(h)
            .map_err(|e| at.error("sample_time", e.to_string()))?;
    }
    Ok(Box::new(c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{LimitsModel, Model, ModelFile};
    use drake_core::controllers::tvlqr;
    use drake_core::primitives::lti::LinearSystem;
    use nalgebra::DMatrix;

    /// The double integrator `x'' = u` with its state as output (`x[0]`, `x[1]`).
    fn double_integrator() -> LinearSystem {
        let plant = LinearSystem::new(
            "dint",
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::identity(2, 2),
            DMatrix::zeros(2, 1),
        )
        .unwrap();
        let (fu, fx) = (plant.input_frame(), plant.state_frame());
        plant.with_frames(fu, fx.clone(), fx).unwrap()
    }

    /// A TVLQR of a double integrator along a cubic nominal, written as a model file (JSON
    /// text), read back and built: the same outputs, bit for bit, as the controller in
    /// process, inside the span, at its breaks and after its end; with limits too.
    #[test]
    fn the_built_controller_is_the_one_in_process_bit_for_bit() {
        let plant = double_integrator();
        let times: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
        let xs: Vec<Vec<f64>> = times
            .iter()
            .map(|t| vec![t * t * (3.0 - t), t * (6.0 - 3.0 * t)])
            .collect();
        let us: Vec<Vec<f64>> = times.iter().map(|t| vec![6.0 - 6.0 * t]).collect();
        let x0 = Trajectory::from_samples(plant.state_frame(), &times, &xs, false).unwrap();
        let u0 = Trajectory::from_samples(plant.input_frame(), &times, &us, false).unwrap();
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::from_element(1, 1, 0.3);
        let d = tvlqr(&plant, &x0, &u0, &q, &r, &(&q * 5.0), 1e-9).unwrap();
        let ours = d.controller_for(&plant).unwrap();
        let model = StateFeedbackModel {
            inputs: plant.output_frame().coordinates().to_vec(),
            outputs: plant.input_frame().coordinates().to_vec(),
            k: TrajectoryModel::from_trajectory(&d.k),
            x0: TrajectoryModel::from_trajectory(&d.x0),
            u0: TrajectoryModel::from_trajectory(&d.u0),
            ..Default::default()
        };
        let text =
            serde_json::to_string_pretty(&ModelFile::new(Model::StateFeedback(model))).unwrap();
        let file: ModelFile = serde_json::from_str(&text).unwrap();
        let Model::StateFeedback(m) = &file.model else {
            panic!("kind")
        };
        let at = At::new("c.json", Some(text.clone()));
        let built = build(m, "c", &at).unwrap();
        assert_eq!(built.num_inputs(), 2);
        assert_eq!(built.input_frame().coordinates(), ["x[0]", "x[1]"]);
        let check = |a: &dyn System, b: &dyn System, x: &[f64]| {
            let mut t = -0.5;
            while t < 3.0 {
                let (mut ya, mut yb) = ([0.0], [0.0]);
                let mut sa = vec![0.0; a.num_states()];
                let mut sb = vec![0.0; b.num_states()];
                a.initial_state(t, x, &mut sa);
                b.initial_state(t, x, &mut sb);
                a.output(t, &sa, x, &mut ya).unwrap();
                b.output(t, &sb, x, &mut yb).unwrap();
                assert_eq!(
                    ya[0].to_bits(),
                    yb[0].to_bits(),
                    "t = {t}: {ya:?} vs {yb:?}"
                );
                t += 0.0123;
            }
        };
        check(&ours, built.as_ref(), &[0.3, -0.2]);
        // After the end: the final law held.
        let mut y = [0.0];
        built.output(5.0, &[], &[0.3, -0.2], &mut y).unwrap();
        let (kf, xf, uf) = (d.k_at(2.0), d.x0.eval(2.0), d.u0.eval(2.0));
        assert_eq!((xf.clone(), uf.clone()), (vec![4.0, 0.0], vec![-6.0]));
        let want = uf[0] - kf[(0, 0)] * (0.3 - xf[0]) - kf[(0, 1)] * (-0.2 - xf[1]);
        assert!(
            (y[0] - want).abs() < 1e-9 * want.abs().max(1.0),
            "{y:?} vs {want}"
        );
        // With limits.
        let mut m = m.clone();
        m.input_limits = Some(LimitsModel {
            min: vec![-1.0],
            max: vec![2.0],
        });
        let limited = build(&m, "c", &at).unwrap();
        let ours = ours.with_input_limits(vec![-1.0], vec![2.0]).unwrap();
        check(&ours, limited.as_ref(), &[0.3, -0.2]);
        assert_eq!(limited.num_zero_crossings(), ours.num_zero_crossings());
    }

    /// A constant law (one constant piece per trajectory, as `drake lqr --input-limits`
    /// writes it) with limits and a sample time: the same closed loop as core's constant,
    /// limited, sampled `StateFeedback` (to rounding: the law's sum runs in another order); a
    /// bad period is refused naming `sample_time`.
    #[test]
    fn a_constant_sampled_limited_law_is_cores() {
        use drake_core::combinations::feedback;
        use drake_core::{simulate, SimulationOptions};
        let plant = double_integrator();
        let k = DMatrix::from_row_slice(1, 2, &[2.0, 1.5]);
        let (x0, u0) = ([0.5, 0.0], [0.25]);
        let ours = StateFeedback::new("c", k.clone(), &x0, &u0)
            .unwrap()
            .for_plant(&plant)
            .unwrap()
            .with_input_limits(vec![-0.4], vec![0.4])
            .unwrap()
            .sampled(0.05)
            .unwrap();
        let constant = |v: &[f64], name: &str, n: usize| {
            let mut t = Trajectory::new(Frame::indexed(name, name, n));
            t.push_constant(0.0, 1.0, v);
            TrajectoryModel::from_trajectory(&t)
        };
        let mut m = StateFeedbackModel {
            inputs: plant.output_frame().coordinates().to_vec(),
            outputs: plant.input_frame().coordinates().to_vec(),
            k: constant(k.as_slice(), "K", 2),
            x0: constant(&x0, "x0", 2),
            u0: constant(&u0, "u0", 1),
            input_limits: Some(LimitsModel {
                min: vec![-0.4],
                max: vec![0.4],
            }),
            sample_time: Some(0.05),
            ..Default::default()
        };
        let at = At::new("c.json", None);
        let built = build(&m, "c", &at).unwrap();
        assert_eq!(built.num_discrete_states(), ours.num_discrete_states());
        let run = |c: Box<dyn System>| {
            let sys = feedback(plant.clone(), c).unwrap();
            let mut x = vec![0.0; sys.num_states()];
            sys.initial_state(0.0, &[], &mut x);
            let n = x.len();
            x[n - 2..].copy_from_slice(&[-1.0, 0.3]);
            simulate(
                &sys,
                (0.0, 4.0),
                Some(&x),
                &SimulationOptions::with_tolerance(1e-10),
            )
            .unwrap()
            .final_state
        };
        let (a, b) = (run(Box::new(ours)), run(built));
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() <= 1e-12 * p.abs().max(1.0), "{a:?} vs {b:?}");
        }
        m.sample_time = Some(0.0);
        let e = build(&m, "c", &at).err().expect("a zero period is refused");
        assert!(e.to_string().contains("sample_time"), "{e}");
    }

    #[test]
    fn malformed_trajectories_name_the_part_and_line() {
        let tr = TrajectoryModel {
            t0: vec![0.0, 1.0],
            t1: vec![1.0, 2.0],
            coefficients: vec![vec![vec![0.0, 1.0]], vec![vec![1.0, 1.0]]],
            segment_starts: vec![0],
        };
        let model = StateFeedbackModel {
            inputs: vec!["x".into()],
            outputs: vec!["u".into()],
            k: tr.clone(),
            x0: tr.clone(),
            u0: tr,
            ..Default::default()
        };
        let text = |m: &StateFeedbackModel| {
            serde_json::to_string_pretty(&ModelFile::new(Model::StateFeedback(m.clone()))).unwrap()
        };
        let err = |m: &StateFeedbackModel| {
            let t = text(m);
            match build(m, "c", &At::new("c.json", Some(t))) {
                Ok(_) => panic!("a malformed model was accepted"),
                Err(e) => e,
            }
        };
        assert!(build(&model, "c", &At::new("c.json", None)).is_ok());
        let mut m = model.clone();
        m.x0.t0[1] = 0.5;
        let e = err(&m);
        assert_eq!(e.element.as_deref(), Some("x0.t0"), "{e}");
        assert!(e.message.contains("t0[1] = 0.5 is before t1[0] = 1"), "{e}");
        let line = text(&m).lines().position(|l| l.contains("\"x0\"")).unwrap() + 1;
        assert_eq!(e.line, Some(line), "{e}");
        let mut m = model.clone();
        m.u0.coefficients[1] = vec![vec![1.0], vec![2.0]];
        let e = err(&m);
        assert_eq!(e.element.as_deref(), Some("u0.coefficients"), "{e}");
        assert!(
            e.message.contains("piece 1 has 2 elements, expected 1"),
            "{e}"
        );
        let mut m = model.clone();
        m.k.coefficients[0][0] = vec![0.0; 9];
        assert!(err(&m).message.contains("has 9 coefficients"));
        let mut m = model.clone();
        m.k.t1.pop();
        let e = err(&m);
        assert_eq!(e.element.as_deref(), Some("K.t1"), "{e}");
        let mut m = model.clone();
        m.input_limits = Some(LimitsModel {
            min: vec![1.0],
            max: vec![0.0],
        });
        assert!(err(&m).to_string().contains("input_limits"));
        let mut m = model;
        m.x0.t0.clear();
        m.x0.t1.clear();
        m.x0.coefficients.clear();
        assert!(err(&m)
            .to_string()
            .contains("x0.t0: the trajectory has no pieces"));
    }
}
