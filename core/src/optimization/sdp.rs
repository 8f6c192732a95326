//! Semidefinite programs `min c^T x` subject to linear equalities, linear inequalities and
//! symmetric matrices of variables constrained positive semidefinite, solved by clarabel.

use crate::error::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A sparse linear form `sum a_k x_k` over variable indices.
pub type LinearForm = Vec<(usize, f64)>;

/// A semidefinite program in the scalar variables `x_0 .. x_{n-1}`.
#[derive(Clone, Debug, Default)]
pub struct Sdp {
    num_vars: usize,
    objective: LinearForm,
    equalities: Vec<(LinearForm, f64)>,
    inequalities: Vec<(LinearForm, f64)>,
    /// Each block: its size and the variable of each entry of the upper triangle, by
    /// columns (`(0,0), (0,1), (1,1), (0,2), ...`).
    psd: Vec<(usize, Vec<usize>)>,
}

/// How an SDP ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SdpStatus {
    /// Solved to the solver's tolerances.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// Certified infeasible.
    Infeasible,
    /// Unbounded (dual infeasible).
    Unbounded,
    /// The solver stopped without an answer (iterations, numerical trouble).
    Failed,
}

/// A solution of an [`Sdp`].
#[derive(Clone, Debug)]
pub struct SdpSolution {
    /// How it ended.
    pub status: SdpStatus,
    /// The variables (meaningful for [`SdpStatus::Solved`] and
    /// [`SdpStatus::AlmostSolved`]).
    pub x: Vec<f64>,
    /// The objective value.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl SdpSolution {
    /// Whether a (possibly reduced-accuracy) solution was found.
    pub fn is_solved(&self) -> bool {
        matches!(self.status, SdpStatus::Solved | SdpStatus::AlmostSolved)
    }
}

impl Sdp {
    /// An empty program.
    pub fn new() -> Self {
        Sdp::default()
    }
    /// Number of variables.
    pub fn num_vars(&self) -> usize {
        self.num_vars
    }
    /// Adds a free scalar variable and returns its index.
    pub fn add_variable(&mut self) -> usize {
        self.num_vars += 1;
        self.num_vars - 1
    }
    /// Adds an `n x n` symmetric matrix of new variables constrained positive semidefinite;
    /// returns the variable index of each entry (`m[i][j] == m[j][i]`).
    pub fn add_psd_matrix(&mut self, n: usize) -> Vec<Vec<usize>> {
        let mut m = vec![vec![0; n]; n];
        let mut tri = Vec::with_capacity(n * (n + 1) / 2);
        for j in 0..n {
            for i in 0..=j {
                let v = self.add_variable();
                m[i][j] = v;
                m[j][i] = v;
                tri.push(v);
            }
        }
        self.psd.push((n, tri));
        m
    }
    /// Adds the constraint `form = rhs`.
    pub fn add_equality(&mut self, form: LinearForm, rhs: f64) {
        self.equalities.push((form, rhs));
    }
    /// Adds the constraint `form >= rhs`.
    pub fn add_inequality(&mut self, form: LinearForm, rhs: f64) {
        self.inequalities.push((form, rhs));
    }
    /// Sets the objective `min form` (default: feasibility, `min 0`).
    pub fn minimize(&mut self, form: LinearForm) {
        self.objective = form;
    }

    /// Solves the program. Errors only for an index beyond the variables
    /// ([`Error::InvalidArgument`]) or data clarabel refuses; infeasibility is a status.
    pub fn solve(&self) -> Result<SdpSolution> {
        let n = self.num_vars;
        let check = |form: &LinearForm| -> Result<()> {
            match form.iter().find(|(k, _)| *k >= n) {
                Some((k, _)) => Err(Error::invalid(
                    "sdp",
                    format!("variable {k} does not exist ({n} variables)"),
                )),
                None => Ok(()),
            }
        };
        check(&self.objective)?;
        let (mut ri, mut ci, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut row = 0;
        let mut push_row = |form: &LinearForm, sign: f64, rhs: f64, b: &mut Vec<f64>| {
            for &(k, a) in form {
                ri.push(row);
                ci.push(k);
                vals.push(sign * a);
            }
            b.push(sign * rhs);
            row += 1;
        };
        let mut cones = Vec::new();
        for (form, rhs) in &self.equalities {
            check(form)?;
            push_row(form, 1.0, *rhs, &mut b);
        }
        if !self.equalities.is_empty() {
            cones.push(SupportedConeT::ZeroConeT(self.equalities.len()));
        }
        // form >= rhs  <=>  s = form - rhs >= 0  <=>  -form x + s = -rhs.
        for (form, rhs) in &self.inequalities {
            check(form)?;
            push_row(form, -1.0, *rhs, &mut b);
        }
        if !self.inequalities.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.inequalities.len()));
        }
        // s = svec(X): diagonal entries as they are, off-diagonal ones times sqrt(2). Blocks
        // of size 1 and 2 go to cheaper cones (no dense factorizations, no BLAS calls): `X =
        // [x] >= 0` is a nonnegative row, and `[[a, b], [b, c]] >= 0` is the second-order cone
        // `|(a - c, 2 b)| <= a + c`.
        let ones: Vec<usize> = self
            .psd
            .iter()
            .filter(|(size, _)| *size == 1)
            .map(|(_, tri)| tri[0])
            .collect();
        for &v in &ones {
            push_row(&vec![(v, 1.0)], -1.0, 0.0, &mut b);
        }
        if !ones.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(ones.len()));
        }
        for (size, tri) in &self.psd {
            match *size {
                1 => {}
                2 => {
                    let (a, bb, c) = (tri[0], tri[1], tri[2]);
                    push_row(&vec![(a, 1.0), (c, 1.0)], -1.0, 0.0, &mut b);
                    push_row(&vec![(a, 1.0), (c, -1.0)], -1.0, 0.0, &mut b);
                    push_row(&vec![(bb, 2.0)], -1.0, 0.0, &mut b);
                    cones.push(SupportedConeT::SecondOrderConeT(3));
                }
                _ => {
                    let mut k = 0;
                    for j in 0..*size {
                        for i in 0..=j {
                            let scale = if i == j {
                                1.0
                            } else {
                                std::f64::consts::SQRT_2
                            };
                            push_row(&vec![(tri[k], scale)], -1.0, 0.0, &mut b);
                            k += 1;
                        }
                    }
                    cones.push(SupportedConeT::PSDTriangleConeT(*size));
                }
            }
        }
        let m = row;
        let a = CscMatrix::new_from_triplets(m, n, ri, ci, vals);
        let p = CscMatrix::zeros((n, n));
        let mut c = vec![0.0; n];
        for &(k, v) in &self.objective {
            c[k] += v;
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
            .map_err(|e| Error::invalid("sdp", format!("solver settings: {e:?}")))?;
        // clarabel's PSD cones call BLAS/LAPACK, which load on first use (core/lazy-blas):
        // a missing library is an error here, not an abort inside the solver.
        if cones
            .iter()
            .any(|c| matches!(c, SupportedConeT::PSDTriangleConeT(_)))
        {
            netlib_src::load().map_err(|message| Error::Unsupported {
                system: "sdp".into(),
                message,
            })?;
        }
        let mut solver = DefaultSolver::new(&p, &c, &a, &b, &cones, settings)
            .map_err(|e| Error::invalid("sdp", format!("clarabel refused the problem: {e:?}")))?;
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => SdpStatus::Solved,
            SolverStatus::AlmostSolved => SdpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                SdpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                SdpStatus::Unbounded
            }
            _ => SdpStatus::Failed,
        };
        Ok(SdpSolution {
            status,
            x: sol.x.clone(),
            objective: sol.obj_val,
            iterations: sol.iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smallest_eigenvalue_as_an_sdp() {
        // max t s.t. M - t I >= 0 for M = [[2, 1], [1, 2]]: t = 1.
        let mut sdp = Sdp::new();
        let t = sdp.add_variable();
        let x = sdp.add_psd_matrix(2);
        let m = [[2.0, 1.0], [1.0, 2.0]];
        for i in 0..2 {
            for j in i..2 {
                // X = M - t I entrywise.
                let mut form = vec![(x[i][j], 1.0)];
                if i == j {
                    form.push((t, 1.0));
                }
                sdp.add_equality(form, m[i][j]);
            }
        }
        sdp.minimize(vec![(t, -1.0)]);
        let sol = sdp.solve().unwrap();
        assert_eq!(sol.status, SdpStatus::Solved);
        assert!((sol.x[t] - 1.0).abs() < 1e-7, "{}", sol.x[t]);
    }

    #[test]
    fn infeasible_and_bad_indices() {
        // x >= 1 and x <= 0.
        let mut sdp = Sdp::new();
        let x = sdp.add_variable();
        sdp.add_inequality(vec![(x, 1.0)], 1.0);
        sdp.add_inequality(vec![(x, -1.0)], 0.0);
        assert_eq!(sdp.solve().unwrap().status, SdpStatus::Infeasible);
        sdp.add_equality(vec![(7, 1.0)], 0.0);
        assert!(sdp.solve().is_err());
    }
}
