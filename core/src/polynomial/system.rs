//! Polynomial systems: dynamics, update, output, mass matrix and state constraints given as
//! polynomials in `z = [x; u; t]`.

use nalgebra::{DMatrix, DVector};

use super::{CompiledPolynomials, Polynomial};
use crate::error::{Error, Result};
use crate::framework::{Frame, SampleTime, System};
use crate::primitives::affine::AffineSystem;
use crate::primitives::lti::{
    check_frames, check_sample_time, combination_prefixes, combined_sample_time,
    default_state_frame, LinearSystem,
};

/// The left-hand side `E(z)` of `E(z) xdot = f(z)` of a continuous [`PolynomialSystem`].
#[derive(Clone, Debug, PartialEq)]
pub enum MassMatrix {
    /// `E = I`: `xdot = f`.
    Identity,
    /// `E = e(z) I`: the rational system `xdot = f / e`.
    Scalar(Polynomial),
    /// A full `n x n` matrix of polynomials, row-major (`E[i][j]` at `i * n + j`).
    Full(Vec<Polynomial>),
}

impl MassMatrix {
    fn map(&self, f: impl Fn(&Polynomial) -> Polynomial) -> MassMatrix {
        match self {
            MassMatrix::Identity => MassMatrix::Identity,
            MassMatrix::Scalar(e) => MassMatrix::Scalar(f(e)),
            MassMatrix::Full(es) => MassMatrix::Full(es.iter().map(f).collect()),
        }
    }
    fn polys(&self) -> &[Polynomial] {
        match self {
            MassMatrix::Identity => &[],
            MassMatrix::Scalar(e) => std::slice::from_ref(e),
            MassMatrix::Full(es) => es,
        }
    }
    /// Entry `(i, j)` of an `n x n` mass matrix as a polynomial in `nvars` variables.
    fn entry(&self, n: usize, i: usize, j: usize, nvars: usize) -> Polynomial {
        match self {
            MassMatrix::Identity => Polynomial::constant(nvars, if i == j { 1.0 } else { 0.0 }),
            MassMatrix::Scalar(e) => {
                if i == j {
                    e.clone()
                } else {
                    Polynomial::zero(nvars)
                }
            }
            MassMatrix::Full(es) => es[i * n + j].clone(),
        }
    }
}

#[derive(Clone, Debug, Default)]
struct Compiled {
    f: CompiledPolynomials,
    g: CompiledPolynomials,
    phi: CompiledPolynomials,
    /// `df_i/dz_k` at `k * nx + i`, `k` over `[x; u]`.
    df: CompiledPolynomials,
    /// `dg_i/dz_k` at `k * ny + i`.
    dg: CompiledPolynomials,
    /// Scalar: one entry; full: `E` column-major (`E[i][j]` at `j * nx + i`).
    e: CompiledPolynomials,
    /// `dE/dz_k` for `k` over `[x; u]`, each laid out as `e`.
    de: CompiledPolynomials,
}

/// A system whose functions are polynomials in the variables `z = [x; u; t]`
/// (`nx + nu + 1` variables: `z_i = x_i` for `i < nx`, `z_{nx+j} = u_j`, `z_{nx+nu} = t`):
///
/// ```text
/// continuous:  E(z) xdot = f(z),   y = g(z),   phi(x) = 0,
/// discrete:    x[n+1] = f(z),      y = g(z),   phi(x) = 0.
/// ```
///
/// Polynomials given with fewer variables are padded (so polynomials in `[x; u]` alone are
/// accepted and the system is then time-invariant). `E` is the identity unless set by
/// [`with_mass_matrix`](Self::with_mass_matrix) or
/// [`with_denominator`](Self::with_denominator) (the rational form `xdot = f / e`); it is
/// solved at every evaluation. Jacobians are exact, from the symbolic derivatives:
/// `d xdot/dz_k = E^-1 (df/dz_k - (dE/dz_k) xdot)`.
///
/// Evaluation of `f` and `g` is allocation-free (compiled term lists); with a full mass matrix
/// the solve uses a stack workspace up to `nx = 8` and a heap one beyond.
#[derive(Clone, Debug)]
pub struct PolynomialSystem {
    name: String,
    nx: usize,
    nu: usize,
    sample_time: Option<SampleTime>,
    f: Vec<Polynomial>,
    g: Vec<Polynomial>,
    mass: MassMatrix,
    phi: Vec<Polynomial>,
    frames: Option<(Frame, Frame, Frame)>,
    initial_state: Option<Vec<f64>>,
    compiled: Compiled,
}

/// Runs `f` with zeroed scratch space of `nf` reals and `ni` indices (on the stack when small).
fn with_scratch<R>(nf: usize, ni: usize, f: impl FnOnce(&mut [f64], &mut [usize]) -> R) -> R {
    let mut fs = [0.0f64; 96];
    let mut is = [0usize; 8];
    let mut fh;
    let mut ih;
    let fbuf: &mut [f64] = if nf <= fs.len() {
        &mut fs[..nf]
    } else {
        fh = vec![0.0; nf];
        &mut fh
    };
    let ibuf: &mut [usize] = if ni <= is.len() {
        &mut is[..ni]
    } else {
        ih = vec![0usize; ni];
        &mut ih
    };
    f(fbuf, ibuf)
}

/// In-place LU with partial pivoting of a column-major `n x n` matrix; false when a pivot is
/// at most `n eps max|a|` (numerically singular).
fn lu_in_place(a: &mut [f64], n: usize, piv: &mut [usize]) -> bool {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return false;
    }
    let tiny = (n as f64) * f64::EPSILON * scale;
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            if a[k * n + i].abs() > best {
                best = a[k * n + i].abs();
                p = i;
            }
        }
        if best <= tiny {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(j * n + k, j * n + p);
            }
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            a[k * n + i] /= d;
        }
        for j in k + 1..n {
            let akj = a[j * n + k];
            if akj != 0.0 {
                for i in k + 1..n {
                    a[j * n + i] -= a[k * n + i] * akj;
                }
            }
        }
    }
    true
}

/// Solves with the factors of [`lu_in_place`], in place.
fn lu_solve(a: &[f64], n: usize, piv: &[usize], b: &mut [f64]) {
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    for j in 0..n {
        let bj = b[j];
        for i in j + 1..n {
            b[i] -= a[j * n + i] * bj;
        }
    }
    for j in (0..n).rev() {
        b[j] /= a[j * n + j];
        let bj = b[j];
        for i in 0..j {
            b[i] -= a[j * n + i] * bj;
        }
    }
}

impl PolynomialSystem {
    /// The polynomials `(x, u, t)` of the variables of a system with `num_states` states and
    /// `num_inputs` inputs, each in `num_states + num_inputs + 1` variables; build `f` and `g`
    /// from them.
    pub fn variables(
        num_states: usize,
        num_inputs: usize,
    ) -> (Vec<Polynomial>, Vec<Polynomial>, Polynomial) {
        let n = num_states + num_inputs + 1;
        let mut v = Polynomial::vars(n);
        let t = v.pop().expect("at least the time variable");
        let u = v.split_off(num_states);
        (v, u, t)
    }

    /// A continuous-time polynomial system `xdot = f(x, u, t)`, `y = g(x, u, t)` with
    /// `f.len()` states.
    ///
    /// Errors ([`Error::InvalidArgument`]) when `f.len() != num_states`, a polynomial has more
    /// than `num_states + num_inputs + 1` variables, or a coefficient is not finite.
    pub fn continuous(
        name: impl Into<String>,
        num_states: usize,
        num_inputs: usize,
        f: Vec<Polynomial>,
        g: Vec<Polynomial>,
    ) -> Result<Self> {
        Self::build(name.into(), num_states, num_inputs, None, f, g)
    }

    /// A discrete-time polynomial system `x[n+1] = f(x, u, t)`, `y = g(x, u, t)`, updating at
    /// the hits of `sample_time` (states are discrete states). Errors as
    /// [`continuous`](Self::continuous) and for an invalid sample time.
    pub fn discrete(
        name: impl Into<String>,
        num_states: usize,
        num_inputs: usize,
        f: Vec<Polynomial>,
        g: Vec<Polynomial>,
        sample_time: SampleTime,
    ) -> Result<Self> {
        let name = name.into();
        check_sample_time(&name, &sample_time)?;
        Self::build(name, num_states, num_inputs, Some(sample_time), f, g)
    }

    fn nvars(&self) -> usize {
        self.nx + self.nu + 1
    }

    fn pad(&self, what: &str, polys: Vec<Polynomial>) -> Result<Vec<Polynomial>> {
        let n = self.nvars();
        polys
            .into_iter()
            .enumerate()
            .map(|(i, p)| {
                if p.nvars() > n {
                    return Err(Error::invalid(
                        &self.name,
                        format!(
                            "{what}[{i}] has {} variables; a system with {} states and {} inputs has {n} ([x; u; t])",
                            p.nvars(),
                            self.nx,
                            self.nu
                        ),
                    ));
                }
                if p.terms().any(|(_, c)| !c.is_finite()) {
                    return Err(Error::invalid(
                        &self.name,
                        format!("{what}[{i}] has a non-finite coefficient"),
                    ));
                }
                Ok(p.with_nvars(n))
            })
            .collect()
    }

    fn build(
        name: String,
        nx: usize,
        nu: usize,
        sample_time: Option<SampleTime>,
        f: Vec<Polynomial>,
        g: Vec<Polynomial>,
    ) -> Result<Self> {
        if f.len() != nx {
            return Err(Error::invalid(
                &name,
                format!("{} state polynomials for {nx} states", f.len()),
            ));
        }
        let mut sys = PolynomialSystem {
            name,
            nx,
            nu,
            sample_time,
            f: Vec::new(),
            g: Vec::new(),
            mass: MassMatrix::Identity,
            phi: Vec::new(),
            frames: None,
            initial_state: None,
            compiled: Compiled::default(),
        };
        sys.f = sys.pad("f", f)?;
        sys.g = sys.pad("g", g)?;
        sys.compile();
        Ok(sys)
    }

    fn compile(&mut self) {
        let (nx, nu) = (self.nx, self.nu);
        let nz = nx + nu;
        let col_major = |polys: &[Polynomial], rows: usize| -> Vec<Polynomial> {
            let mut out = Vec::with_capacity(rows * nz);
            for k in 0..nz {
                for p in polys.iter().take(rows) {
                    out.push(p.derivative(k));
                }
            }
            out
        };
        let e_polys: Vec<Polynomial> = match &self.mass {
            MassMatrix::Identity => Vec::new(),
            MassMatrix::Scalar(e) => vec![e.clone()],
            MassMatrix::Full(es) => (0..nx)
                .flat_map(|j| (0..nx).map(move |i| (i, j)))
                .map(|(i, j)| es[i * nx + j].clone())
                .collect(),
        };
        let de: Vec<Polynomial> = (0..nz)
            .flat_map(|k| e_polys.iter().map(move |p| p.derivative(k)))
            .collect();
        self.compiled = Compiled {
            f: CompiledPolynomials::new(&self.f),
            g: CompiledPolynomials::new(&self.g),
            phi: CompiledPolynomials::new(&self.phi),
            df: CompiledPolynomials::new(&col_major(&self.f, nx)),
            dg: CompiledPolynomials::new(&col_major(&self.g, self.g.len())),
            e: CompiledPolynomials::new(&e_polys),
            de: CompiledPolynomials::new(&de),
        };
    }

    /// The same system with the mass matrix `E(z)` (row-major, `nx * nx` polynomials), i.e.
    /// `E(z) xdot = f(z)`. Errors when the system is discrete, the count is wrong, or a
    /// polynomial has too many variables.
    pub fn with_mass_matrix(mut self, e: Vec<Polynomial>) -> Result<Self> {
        if self.sample_time.is_some() {
            return Err(Error::invalid(
                &self.name,
                "a mass matrix needs a continuous-time system",
            ));
        }
        if e.len() != self.nx * self.nx {
            return Err(Error::invalid(
                &self.name,
                format!(
                    "mass matrix has {} entries, expected {} ({}x{})",
                    e.len(),
                    self.nx * self.nx,
                    self.nx,
                    self.nx
                ),
            ));
        }
        self.mass = MassMatrix::Full(self.pad("E", e)?);
        self.compile();
        Ok(self)
    }

    /// The same system in the rational form `xdot = f(z) / e(z)` (mass matrix `e(z) I`).
    /// Errors as [`with_mass_matrix`](Self::with_mass_matrix).
    pub fn with_denominator(mut self, e: Polynomial) -> Result<Self> {
        if self.sample_time.is_some() {
            return Err(Error::invalid(
                &self.name,
                "a denominator needs a continuous-time system",
            ));
        }
        let e = self.pad("e", vec![e])?.remove(0);
        self.mass = MassMatrix::Scalar(e);
        self.compile();
        Ok(self)
    }

    /// The same system with the state constraints `phi(x) = 0` (reported by
    /// [`System::constraints`]). Errors when a polynomial depends on `u` or `t`.
    pub fn with_constraints(mut self, phi: Vec<Polynomial>) -> Result<Self> {
        let phi = self.pad("phi", phi)?;
        for (i, p) in phi.iter().enumerate() {
            if (self.nx..self.nvars()).any(|v| p.depends_on(v)) {
                return Err(Error::invalid(
                    &self.name,
                    format!("state constraint phi[{i}] depends on the input or time"),
                ));
            }
        }
        self.phi = phi;
        self.compile();
        Ok(self)
    }

    /// The same system with explicit frames. Errors ([`Error::WrongSize`]) on wrong dimensions.
    pub fn with_frames(mut self, input: Frame, state: Frame, output: Frame) -> Result<Self> {
        check_frames(
            &self.name,
            &input,
            &state,
            &output,
            (self.nu, self.nx, self.g.len()),
        )?;
        self.frames = Some((input, state, output));
        Ok(self)
    }

    /// The same system under another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The same system with a default initial state. Errors on a wrong length or non-finite
    /// value.
    pub fn with_initial_state(mut self, x0: &[f64]) -> Result<Self> {
        if x0.len() != self.nx {
            return Err(Error::WrongSize {
                system: self.name.clone(),
                what: "initial state".into(),
                expected: self.nx,
                got: x0.len(),
            });
        }
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(&self.name, "initial state is not finite"));
        }
        self.initial_state = Some(x0.to_vec());
        Ok(self)
    }

    /// The state polynomials `f` (dynamics right-hand side or update), in `nx + nu + 1`
    /// variables.
    pub fn f(&self) -> &[Polynomial] {
        &self.f
    }
    /// The output polynomials `g`.
    pub fn g(&self) -> &[Polynomial] {
        &self.g
    }
    /// The mass matrix.
    pub fn mass_matrix(&self) -> &MassMatrix {
        &self.mass
    }
    /// The state-constraint polynomials `phi`.
    pub fn constraint_polynomials(&self) -> &[Polynomial] {
        &self.phi
    }
    /// Whether the system is discrete-time.
    pub fn is_discrete(&self) -> bool {
        self.sample_time.is_some()
    }
    /// The sample time, `None` for a continuous-time system.
    pub fn sample_time(&self) -> Option<SampleTime> {
        self.sample_time
    }

    /// The polynomial form of a linear system.
    pub fn from_linear(sys: &LinearSystem) -> Self {
        Self::from_affine(&AffineSystem::from(sys.clone()))
    }

    /// The polynomial form of an affine system (same name, frames, sample time, initial
    /// state).
    pub fn from_affine(sys: &AffineSystem) -> Self {
        let (nx, nu) = (sys.a().nrows(), sys.b().ncols());
        let n = nx + nu + 1;
        let row = |m1: &DMatrix<f64>, m2: &DMatrix<f64>, c: f64, i: usize| {
            let mut terms = vec![(vec![0; n], c)];
            for j in 0..nx {
                let mut e = vec![0; n];
                e[j] = 1;
                terms.push((e, m1[(i, j)]));
            }
            for k in 0..nu {
                let mut e = vec![0; n];
                e[nx + k] = 1;
                terms.push((e, m2[(i, k)]));
            }
            Polynomial::from_terms(n, terms)
        };
        let f = (0..nx)
            .map(|i| row(sys.a(), sys.b(), sys.f0()[i], i))
            .collect();
        let g = (0..sys.c().nrows())
            .map(|i| row(sys.c(), sys.d(), sys.y0()[i], i))
            .collect();
        let mut out = Self::build(sys.name().to_string(), nx, nu, sys.sample_time(), f, g)
            .expect("an affine system has consistent sizes");
        out.frames = Some((sys.input_frame(), sys.state_frame(), sys.output_frame()));
        let mut x0 = vec![0.0; nx];
        sys.initial_state(0.0, &vec![0.0; nu], &mut x0);
        if x0.iter().any(|&v| v != 0.0) {
            out.initial_state = Some(x0);
        }
        out
    }

    /// The affine system equal to this one (Drake's `extractAffineSystem`), when `f` and `g`
    /// have degree at most 1, nothing depends on `t`, and the mass matrix is constant (it is
    /// then inverted into `A`, `B`, `f0`). Errors ([`Error::Unsupported`]) otherwise, or when
    /// the constant mass matrix is singular. State constraints are dropped.
    pub fn to_affine(&self) -> Result<AffineSystem> {
        let unsupported = |message: String| Error::Unsupported {
            system: self.name.clone(),
            message,
        };
        let tv = self.nx + self.nu;
        let all = self.f.iter().chain(&self.g).chain(self.mass.polys().iter());
        for p in all.clone() {
            if p.depends_on(tv) {
                return Err(unsupported("to_affine: depends on time".into()));
            }
        }
        if self.f.iter().chain(&self.g).any(|p| p.degree() > 1) {
            return Err(unsupported("to_affine: degree > 1".into()));
        }
        if self.mass.polys().iter().any(|p| p.degree() > 0) {
            return Err(unsupported("to_affine: mass matrix is not constant".into()));
        }
        let (nx, nu) = (self.nx, self.nu);
        let unit = |j: usize| {
            let mut e = vec![0; self.nvars()];
            e[j] = 1;
            e
        };
        let coeffs = |polys: &[Polynomial]| {
            let r = polys.len();
            let a = DMatrix::from_fn(r, nx, |i, j| polys[i].coefficient(&unit(j)));
            let b = DMatrix::from_fn(r, nu, |i, k| polys[i].coefficient(&unit(nx + k)));
            let c0 = DVector::from_fn(r, |i, _| polys[i].constant_term());
            (a, b, c0)
        };
        let (mut a, mut b, mut f0) = coeffs(&self.f);
        let (c, d, y0) = coeffs(&self.g);
        if self.mass != MassMatrix::Identity {
            let e = DMatrix::from_fn(nx, nx, |i, j| {
                self.mass.entry(nx, i, j, self.nvars()).constant_term()
            });
            let lu = e.lu();
            let solve = |m: &DMatrix<f64>| {
                lu.solve(m)
                    .ok_or_else(|| unsupported("to_affine: singular mass matrix".into()))
            };
            a = solve(&a)?;
            b = solve(&b)?;
            f0 = DVector::from_column_slice(
                solve(&DMatrix::from_column_slice(nx, 1, f0.as_slice()))?.as_slice(),
            );
        }
        let lin = match self.sample_time {
            Some(st) => LinearSystem::discrete(self.name.clone(), a, b, c, d, st)?,
            None => LinearSystem::new(self.name.clone(), a, b, c, d)?,
        };
        let lin = lin.with_frames(self.input_frame(), self.state_frame(), self.output_frame())?;
        let lin = match &self.initial_state {
            Some(x0) => lin.with_initial_state(x0)?,
            None => lin,
        };
        AffineSystem::from_linear(lin, f0, y0)
    }

    fn frames_or_default(&self) -> (Frame, Frame, Frame) {
        (self.input_frame(), self.state_frame(), self.output_frame())
    }

    /// Substitutes into every polynomial of `self` the variables `[x; u; t] -> subs`.
    fn substituted(
        &self,
        subs: &[Polynomial],
    ) -> (
        Vec<Polynomial>,
        Vec<Polynomial>,
        MassMatrix,
        Vec<Polynomial>,
    ) {
        let s = |ps: &[Polynomial]| ps.iter().map(|p| p.substitute(subs)).collect::<Vec<_>>();
        (
            s(&self.f),
            s(&self.g),
            self.mass.map(|p| p.substitute(subs)),
            s(&self.phi),
        )
    }

    /// The cascade combination, staying polynomial: `a`'s output polynomials are substituted
    /// for `b`'s input variables. State `[x_a; x_b]`, input `u_a`, output `y_b`, mass matrix
    /// block diagonal (with `E_b` evaluated along `u_b = g_a`), constraints of both. Name
    /// `"{a}_cascade_{b}"`; frames as [`LinearSystem::cascade`].
    ///
    /// Errors: [`Error::FrameMismatch`] when `a`'s output count differs from `b`'s input count;
    /// [`Error::InvalidArgument`] when the time types or sample times differ.
    pub fn cascade(a: &PolynomialSystem, b: &PolynomialSystem) -> Result<PolynomialSystem> {
        if a.g.len() != b.nu {
            return Err(Error::FrameMismatch {
                from_system: a.name.clone(),
                from_frame: format!("{} [{} coordinates]", a.output_frame(), a.g.len()),
                to_system: b.name.clone(),
                to_frame: format!("{} [{} coordinates]", b.input_frame(), b.nu),
            });
        }
        let st = combined_sample_time(
            "cascade",
            (&a.name, a.nx, a.sample_time),
            (&b.name, b.nx, b.sample_time),
        )?;
        let (n1, n2, m) = (a.nx, b.nx, a.nu);
        let (x1, x2, u, t) = Self::combined_vars(n1, n2, m);
        let sa: Vec<Polynomial> = x1.iter().chain(&u).chain([&t]).cloned().collect();
        let (f1, g1, e1, phi1) = a.substituted(&sa);
        let sb: Vec<Polynomial> = x2.iter().chain(&g1).chain([&t]).cloned().collect();
        let (f2, g2, e2, phi2) = b.substituted(&sb);
        let name = format!("{}_cascade_{}", a.name, b.name);
        let fa = a.frames_or_default();
        let fb = b.frames_or_default();
        Self::assemble(
            name,
            st,
            (n1, n2, m),
            (f1, f2, g2),
            (e1, e2),
            (phi1, phi2),
            (a, b),
            (fa.0.clone(), fb.2.clone()),
        )
    }

    /// The feedback combination, staying polynomial, with Drake MATLAB's positive convention
    /// (as [`LinearSystem::feedback`]): `u_a = u + y_b`, `u_b = y_a`, output `y_a`. The loop
    /// is closed by substitution, which needs one of the two systems to have no direct
    /// feedthrough (its output polynomials free of its input variables). State
    /// `[x_a; x_b]`; input and output frames `a`'s; name `"{a}_feedback_{b}"`.
    ///
    /// Errors: [`Error::FrameMismatch`] on mismatched sizes; [`Error::AlgebraicLoop`] naming
    /// both when both have direct feedthrough; [`Error::InvalidArgument`] when the time types
    /// or sample times differ.
    pub fn feedback(a: &PolynomialSystem, b: &PolynomialSystem) -> Result<PolynomialSystem> {
        let mismatch = |from: &PolynomialSystem, to: &PolynomialSystem| Error::FrameMismatch {
            from_system: from.name.clone(),
            from_frame: format!("{} [{} coordinates]", from.output_frame(), from.g.len()),
            to_system: to.name.clone(),
            to_frame: format!("{} [{} coordinates]", to.input_frame(), to.nu),
        };
        if a.g.len() != b.nu {
            return Err(mismatch(a, b));
        }
        if b.g.len() != a.nu {
            return Err(mismatch(b, a));
        }
        let st = combined_sample_time(
            "feedback-connect",
            (&a.name, a.nx, a.sample_time),
            (&b.name, b.nx, b.sample_time),
        )?;
        let (n1, n2, m) = (a.nx, b.nx, a.nu);
        let (x1, x2, u, t) = Self::combined_vars(n1, n2, m);
        let nv = n1 + n2 + m + 1;
        let zeros = |k: usize| vec![Polynomial::zero(nv); k];
        let chain = |x: &[Polynomial], v: &[Polynomial]| -> Vec<Polynomial> {
            x.iter().chain(v).chain([&t]).cloned().collect()
        };
        let (u1, y1) = if !a.direct_feedthrough() {
            let y1: Vec<Polynomial> =
                a.g.iter()
                    .map(|p| p.substitute(&chain(&x1, &zeros(m))))
                    .collect();
            let y2: Vec<Polynomial> = b.g.iter().map(|p| p.substitute(&chain(&x2, &y1))).collect();
            let u1: Vec<Polynomial> = u.iter().zip(&y2).map(|(a, b)| a + b).collect();
            (u1, y1)
        } else if !b.direct_feedthrough() {
            let y2: Vec<Polynomial> =
                b.g.iter()
                    .map(|p| p.substitute(&chain(&x2, &zeros(b.nu))))
                    .collect();
            let u1: Vec<Polynomial> = u.iter().zip(&y2).map(|(a, b)| a + b).collect();
            let y1: Vec<Polynomial> = a.g.iter().map(|p| p.substitute(&chain(&x1, &u1))).collect();
            (u1, y1)
        } else {
            return Err(Error::AlgebraicLoop {
                systems: vec![a.name.clone(), b.name.clone()],
            });
        };
        let (f1, _, e1, phi1) = a.substituted(&chain(&x1, &u1));
        let (f2, _, e2, phi2) = b.substituted(&chain(&x2, &y1));
        let name = format!("{}_feedback_{}", a.name, b.name);
        let fa = a.frames_or_default();
        Self::assemble(
            name,
            st,
            (n1, n2, m),
            (f1, f2, y1),
            (e1, e2),
            (phi1, phi2),
            (a, b),
            (fa.0.clone(), fa.2.clone()),
        )
    }

    fn combined_vars(
        n1: usize,
        n2: usize,
        m: usize,
    ) -> (
        Vec<Polynomial>,
        Vec<Polynomial>,
        Vec<Polynomial>,
        Polynomial,
    ) {
        let (mut x, u, t) = Self::variables(n1 + n2, m);
        let x2 = x.split_off(n1);
        (x, x2, u, t)
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        name: String,
        st: Option<SampleTime>,
        (n1, n2, m): (usize, usize, usize),
        (f1, f2, g): (Vec<Polynomial>, Vec<Polynomial>, Vec<Polynomial>),
        (e1, e2): (MassMatrix, MassMatrix),
        (phi1, phi2): (Vec<Polynomial>, Vec<Polynomial>),
        (a, b): (&PolynomialSystem, &PolynomialSystem),
        (input, output): (Frame, Frame),
    ) -> Result<PolynomialSystem> {
        let n = n1 + n2;
        let nv = n + m + 1;
        let f: Vec<Polynomial> = f1.into_iter().chain(f2).collect();
        let mut sys = Self::build(name.clone(), n, m, st, f, g)?;
        if e1 != MassMatrix::Identity || e2 != MassMatrix::Identity {
            let mut e = vec![Polynomial::zero(nv); n * n];
            for i in 0..n1 {
                for j in 0..n1 {
                    e[i * n + j] = e1.entry(n1, i, j, nv);
                }
            }
            for i in 0..n2 {
                for j in 0..n2 {
                    e[(n1 + i) * n + n1 + j] = e2.entry(n2, i, j, nv);
                }
            }
            sys = sys.with_mass_matrix(e)?;
        }
        let phi: Vec<Polynomial> = phi1.into_iter().chain(phi2).collect();
        if !phi.is_empty() {
            sys = sys.with_constraints(phi)?;
        }
        let fa = a.frames_or_default();
        let fb = b.frames_or_default();
        let (pa, pb) = combination_prefixes(&a.name, &b.name);
        let state = Frame::concat(
            format!("{name}_x"),
            &[(Some(pa.as_str()), &fa.1), (Some(pb.as_str()), &fb.1)],
        );
        sys = sys.with_frames(input, state, output)?;
        if a.initial_state.is_some() || b.initial_state.is_some() {
            let mut x0 = a.initial_state.clone().unwrap_or(vec![0.0; a.nx]);
            x0.extend(b.initial_state.clone().unwrap_or(vec![0.0; b.nx]));
            sys.initial_state = Some(x0);
        }
        Ok(sys)
    }

    /// Evaluates `xdot` (continuous) into `out`, solving the mass matrix.
    fn eval_xdot(&self, t: f64, x: &[f64], u: &[f64], out: &mut [f64]) -> Result<()> {
        let (nx, nu) = (self.nx, self.nu);
        let var = |v: usize| {
            if v < nx {
                x[v]
            } else if v < nx + nu {
                u[v - nx]
            } else {
                t
            }
        };
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.compiled.f.eval_with(i, &var);
        }
        match &self.mass {
            MassMatrix::Identity => Ok(()),
            MassMatrix::Scalar(_) => {
                let e = self.compiled.e.eval_with(0, &var);
                if e == 0.0 || !e.is_finite() {
                    return Err(self.singular_mass(t, x));
                }
                for o in out.iter_mut() {
                    *o /= e;
                }
                Ok(())
            }
            MassMatrix::Full(_) => with_scratch(nx * nx, nx, |w, piv| {
                for (k, wk) in w.iter_mut().enumerate() {
                    *wk = self.compiled.e.eval_with(k, &var);
                }
                if !lu_in_place(w, nx, piv) {
                    return Err(self.singular_mass(t, x));
                }
                lu_solve(w, nx, piv, out);
                Ok(())
            }),
        }
    }

    fn singular_mass(&self, t: f64, x: &[f64]) -> Error {
        Error::model(
            &self.name,
            t,
            format!("mass matrix is singular at x = {x:?}"),
        )
    }

    /// The Jacobian of the discrete update `x[n+1] = f(z)`: `df/dx` (`nx x nx`) and `df/du`
    /// (`nx x nu`), column-major, exact. For a continuous system, the Jacobian of the
    /// right-hand side `f` (not of `xdot` when there is a mass matrix).
    pub fn update_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) {
        let (nx, nu) = (self.nx, self.nu);
        let var = |v: usize| {
            if v < nx {
                x[v]
            } else if v < nx + nu {
                u[v - nx]
            } else {
                t
            }
        };
        for (k, o) in dfdx.iter_mut().chain(dfdu.iter_mut()).enumerate() {
            *o = self.compiled.df.eval_with(k, &var);
        }
    }
}

impl System for PolynomialSystem {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> crate::framework::SystemKind {
        crate::framework::SystemKind {
            structure: crate::framework::Structure::Polynomial,
            ..crate::framework::SystemKind::GENERAL
        }
    }
    fn structured(&self, form: std::any::TypeId) -> Option<&dyn std::any::Any> {
        crate::framework::structured_self(self, form)
    }
    fn num_continuous_states(&self) -> usize {
        if self.is_discrete() {
            0
        } else {
            self.nx
        }
    }
    fn num_discrete_states(&self) -> usize {
        if self.is_discrete() {
            self.nx
        } else {
            0
        }
    }
    fn num_inputs(&self) -> usize {
        self.nu
    }
    fn num_outputs(&self) -> usize {
        self.g.len()
    }
    /// Whether some output polynomial contains an input variable.
    fn direct_feedthrough(&self) -> bool {
        (0..self.nu).any(|i| self.g.iter().any(|p| p.depends_on(self.nx + i)))
    }
    /// Whether `g[output]` contains `u[input]`.
    fn feedthrough(&self, output: usize, input: usize) -> bool {
        input < self.nu
            && self
                .g
                .get(output)
                .is_some_and(|p| p.depends_on(self.nx + input))
    }
    /// Whether no polynomial contains `t`.
    fn time_invariant(&self) -> bool {
        let tv = self.nx + self.nu;
        !self
            .f
            .iter()
            .chain(&self.g)
            .chain(self.mass.polys())
            .any(|p| p.depends_on(tv))
    }
    fn is_smooth(&self) -> bool {
        true
    }
    fn sample_times(&self) -> Vec<SampleTime> {
        match self.sample_time {
            Some(st) if self.nx > 0 => vec![st],
            _ => Vec::new(),
        }
    }
    fn input_frame(&self) -> Frame {
        match &self.frames {
            Some(f) => f.0.clone(),
            None => Frame::indexed(format!("{}_u", self.name), "u", self.nu),
        }
    }
    fn state_frame(&self) -> Frame {
        match &self.frames {
            Some(f) => f.1.clone(),
            None => default_state_frame(&self.name, self.nx, self.is_discrete()),
        }
    }
    fn output_frame(&self) -> Frame {
        match &self.frames {
            Some(f) => f.2.clone(),
            None => Frame::indexed(format!("{}_y", self.name), "y", self.g.len()),
        }
    }
    fn initial_state(&self, _t0: f64, _u: &[f64], x: &mut [f64]) {
        match &self.initial_state {
            Some(x0) => x.copy_from_slice(x0),
            None => x.fill(0.0),
        }
    }
    /// `xdot = E(z)^-1 f(z)`; errors ([`Error::Model`]) where `E` is singular. Nothing for a
    /// discrete system.
    #[inline]
    fn dynamics(&self, t: f64, x: &[f64], u: &[f64], xcdot: &mut [f64]) -> Result<()> {
        if self.is_discrete() {
            return Ok(());
        }
        self.eval_xdot(t, x, u, xcdot)
    }
    /// `x_d+ = f(z)` for a discrete system.
    fn update(
        &self,
        t: f64,
        _hits: &[usize],
        x: &[f64],
        u: &[f64],
        xd_next: &mut [f64],
    ) -> Result<()> {
        if !self.is_discrete() {
            return Ok(());
        }
        let (nx, nu) = (self.nx, self.nu);
        let var = |v: usize| {
            if v < nx {
                x[v]
            } else if v < nx + nu {
                u[v - nx]
            } else {
                t
            }
        };
        for (i, o) in xd_next.iter_mut().enumerate() {
            *o = self.compiled.f.eval_with(i, &var);
        }
        Ok(())
    }
    /// `y = g(z)`.
    #[inline]
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) -> Result<()> {
        let (nx, nu) = (self.nx, self.nu);
        let var = |v: usize| {
            if v < nx {
                x[v]
            } else if v < nx + nu {
                u[v - nx]
            } else {
                t
            }
        };
        for (i, o) in y.iter_mut().enumerate() {
            *o = self.compiled.g.eval_with(i, &var);
        }
        Ok(())
    }
    fn num_constraints(&self) -> usize {
        self.phi.len()
    }
    /// `phi(x)`.
    fn constraints(&self, x: &[f64], phi: &mut [f64]) -> Result<()> {
        let nx = self.nx;
        let var = |v: usize| if v < nx { x[v] } else { 0.0 };
        for (i, o) in phi.iter_mut().enumerate() {
            *o = self.compiled.phi.eval_with(i, &var);
        }
        Ok(())
    }
    /// Exact, from the symbolic derivatives: `E^-1 (df/dz_k - (dE/dz_k) xdot)`. Errors where
    /// `E` is singular. Nothing to write for a discrete system (see
    /// [`PolynomialSystem::update_jacobian`]).
    fn dynamics_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> Result<bool> {
        if self.is_discrete() {
            return Ok(true);
        }
        self.update_jacobian(t, x, u, dfdx, dfdu);
        if self.mass == MassMatrix::Identity {
            return Ok(true);
        }
        let (nx, nu) = (self.nx, self.nu);
        let nz = nx + nu;
        let var = |v: usize| {
            if v < nx {
                x[v]
            } else if v < nx + nu {
                u[v - nx]
            } else {
                t
            }
        };
        let ne = self.compiled.e.len();
        with_scratch(ne + 2 * nx, nx, |w, piv| -> Result<()> {
            let (e, rest) = w.split_at_mut(ne);
            let (xdot, r) = rest.split_at_mut(nx);
            self.eval_xdot(t, x, u, xdot)?;
            for (k, ek) in e.iter_mut().enumerate() {
                *ek = self.compiled.e.eval_with(k, &var);
            }
            let scalar = matches!(self.mass, MassMatrix::Scalar(_));
            if !scalar && !lu_in_place(e, nx, piv) {
                return Err(self.singular_mass(t, x));
            }
            for k in 0..nz {
                let col: &mut [f64] = if k < nx {
                    &mut dfdx[k * nx..(k + 1) * nx]
                } else {
                    &mut dfdu[(k - nx) * nx..(k - nx + 1) * nx]
                };
                if scalar {
                    let dek = self.compiled.de.eval_with(k, &var);
                    for (c, &xd) in col.iter_mut().zip(xdot.iter()) {
                        *c = (*c - dek * xd) / e[0];
                    }
                } else {
                    // r = (dE/dz_k) xdot, dE/dz_k column-major.
                    r.fill(0.0);
                    for (j, &xj) in xdot.iter().enumerate() {
                        for (i, ri) in r.iter_mut().enumerate() {
                            *ri += self.compiled.de.eval_with(k * ne + j * nx + i, &var) * xj;
                        }
                    }
                    for (c, ri) in col.iter_mut().zip(r.iter()) {
                        *c -= ri;
                    }
                    lu_solve(e, nx, piv, col);
                }
            }
            Ok(())
        })?;
        Ok(true)
    }
    /// Exact: `dg/dx`, `dg/du` from the symbolic derivatives.
    fn output_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dgdx: &mut [f64],
        dgdu: &mut [f64],
    ) -> Result<bool> {
        let (nx, nu) = (self.nx, self.nu);
        let var = |v: usize| {
            if v < nx {
                x[v]
            } else if v < nx + nu {
                u[v - nx]
            } else {
                t
            }
        };
        for (k, o) in dgdx.iter_mut().chain(dgdu.iter_mut()).enumerate() {
            *o = self.compiled.dg.eval_with(k, &var);
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::lti::linearize;

    /// The manual's SimpleCTExample, hand-written: xdot = -x + x^3, y = x.
    struct Cubic;
    impl System for Cubic {
        fn name(&self) -> &str {
            "Cubic"
        }
        fn num_continuous_states(&self) -> usize {
            1
        }
        fn num_inputs(&self) -> usize {
            0
        }
        fn num_outputs(&self) -> usize {
            1
        }
        fn dynamics(&self, _t: f64, x: &[f64], _u: &[f64], xdot: &mut [f64]) -> Result<()> {
            xdot[0] = -x[0] + x[0] * x[0] * x[0];
            Ok(())
        }
        fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) -> Result<()> {
            y[0] = x[0];
            Ok(())
        }
    }

    fn cubic_poly() -> PolynomialSystem {
        let (x, _u, _t) = PolynomialSystem::variables(1, 0);
        let f = &x[0].pow(3) - &x[0];
        PolynomialSystem::continuous("Cubic", 1, 0, vec![f], vec![x[0].clone()]).unwrap()
    }

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        fn point(&mut self, n: usize) -> Vec<f64> {
            (0..n).map(|_| self.next()).collect()
        }
    }

    #[test]
    fn cubic_polynomial_system_equals_hand_written_exactly() {
        let p = cubic_poly();
        let mut rng = Rng(1);
        for k in 0..200 {
            let x = [if k == 0 { 0.99 } else { 3.0 * rng.next() }];
            let (mut a, mut b) = ([0.0], [0.0]);
            Cubic.dynamics(0.0, &x, &[], &mut a).unwrap();
            p.dynamics(0.0, &x, &[], &mut b).unwrap();
            assert_eq!(a[0].to_bits(), b[0].to_bits(), "x = {}", x[0]);
            Cubic.output(0.0, &x, &[], &mut a).unwrap();
            p.output(0.0, &x, &[], &mut b).unwrap();
            assert_eq!(a[0].to_bits(), b[0].to_bits());
        }
        assert!(p.time_invariant() && !p.direct_feedthrough() && p.is_smooth());
        assert_eq!(p.state_frame(), Cubic.state_frame());
        assert_eq!(p.output_frame(), Cubic.output_frame());
        // Exact jacobian: -1 + 3 x^2.
        let mut j = [0.0];
        assert!(p
            .dynamics_jacobian(0.0, &[0.5], &[], &mut j, &mut [])
            .unwrap());
        assert_eq!(j[0], -1.0 + 3.0 * 0.25);
    }

    #[test]
    fn cubic_polynomial_system_simulates_identically() {
        use crate::{simulate, SimulationOptions};
        let opts = SimulationOptions::default();
        let hand = simulate(&Cubic, (0.0, 10.0), Some(&[0.99]), &opts).unwrap();
        let poly = simulate(&cubic_poly(), (0.0, 10.0), Some(&[0.99]), &opts).unwrap();
        assert_eq!(hand.state.sample_times(), poly.state.sample_times());
        for t in hand.state.sample_times() {
            assert_eq!(
                hand.state.eval(t)[0].to_bits(),
                poly.state.eval(t)[0].to_bits()
            );
            assert_eq!(
                hand.output.eval(t)[0].to_bits(),
                poly.output.eval(t)[0].to_bits()
            );
        }
        let exact = (1.0 + (0.99f64.powi(-2) - 1.0) * (20.0f64).exp()).powf(-0.5);
        assert!((poly.state.eval(10.0)[0] - exact).abs() < 1e-6);
    }

    fn fd_check(sys: &PolynomialSystem, t: f64, x: &[f64], u: &[f64]) {
        let nx = sys.num_continuous_states();
        let nu = sys.num_inputs();
        let ny = sys.num_outputs();
        let mut dfdx = vec![0.0; nx * nx];
        let mut dfdu = vec![0.0; nx * nu];
        assert!(sys
            .dynamics_jacobian(t, x, u, &mut dfdx, &mut dfdu)
            .unwrap());
        let mut dgdx = vec![0.0; ny * nx];
        let mut dgdu = vec![0.0; ny * nu];
        assert!(sys.output_jacobian(t, x, u, &mut dgdx, &mut dgdu).unwrap());
        let h = 1e-6;
        for k in 0..nx + nu {
            let (mut xp, mut xm, mut up, mut um) = (x.to_vec(), x.to_vec(), u.to_vec(), u.to_vec());
            if k < nx {
                xp[k] += h;
                xm[k] -= h;
            } else {
                up[k - nx] += h;
                um[k - nx] -= h;
            }
            let (mut fp, mut fm) = (vec![0.0; nx], vec![0.0; nx]);
            sys.dynamics(t, &xp, &up, &mut fp).unwrap();
            sys.dynamics(t, &xm, &um, &mut fm).unwrap();
            let (mut gp, mut gm) = (vec![0.0; ny], vec![0.0; ny]);
            sys.output(t, &xp, &up, &mut gp).unwrap();
            sys.output(t, &xm, &um, &mut gm).unwrap();
            for i in 0..nx {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let exact = if k < nx {
                    dfdx[k * nx + i]
                } else {
                    dfdu[(k - nx) * nx + i]
                };
                assert!(
                    (fd - exact).abs() < 1e-6 * (1.0 + exact.abs()),
                    "f {i} {k}: {fd} {exact}"
                );
            }
            for i in 0..ny {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                let exact = if k < nx {
                    dgdx[k * ny + i]
                } else {
                    dgdu[(k - nx) * ny + i]
                };
                assert!((fd - exact).abs() < 1e-6 * (1.0 + exact.abs()), "g {i} {k}");
            }
        }
    }

    /// A 2-state, 1-input system with a full state-dependent mass matrix.
    fn massy() -> PolynomialSystem {
        let (x, u, t) = PolynomialSystem::variables(2, 1);
        let f = vec![
            &x[1] * &x[0] + &u[0],
            -(&x[0].pow(3)) + &t * &x[1] - 0.5 * &u[0] * &x[1],
        ];
        let g = vec![&x[0] * &u[0] + 1.0];
        let e = vec![
            2.0 + x[0].pow(2),
            &x[1] * 0.5,
            Polynomial::constant(4, 0.1),
            3.0 + &x[0] * &x[1],
        ];
        PolynomialSystem::continuous("massy", 2, 1, f, g)
            .unwrap()
            .with_mass_matrix(e)
            .unwrap()
    }

    #[test]
    fn mass_matrix_solves_and_jacobians_match_differences() {
        let s = massy();
        assert!(!s.time_invariant());
        assert!(s.direct_feedthrough() && s.feedthrough(0, 0));
        let mut rng = Rng(5);
        for _ in 0..10 {
            let x = rng.point(2);
            let u = rng.point(1);
            let t = rng.next();
            // E xdot = f.
            let mut xdot = [0.0; 2];
            s.dynamics(t, &x, &u, &mut xdot).unwrap();
            let z = [x[0], x[1], u[0], t];
            let e: Vec<f64> = match s.mass_matrix() {
                MassMatrix::Full(es) => es.iter().map(|p| p.eval(&z)).collect(),
                _ => unreachable!(),
            };
            for i in 0..2 {
                let lhs = e[2 * i] * xdot[0] + e[2 * i + 1] * xdot[1];
                assert!((lhs - s.f()[i].eval(&z)).abs() < 1e-14);
            }
            fd_check(&s, t, &x, &u);
        }
        // Singular mass matrix is a model error.
        let (x, _, _) = PolynomialSystem::variables(1, 0);
        let r = PolynomialSystem::continuous("r", 1, 0, vec![x[0].clone()], vec![])
            .unwrap()
            .with_denominator(x[0].clone())
            .unwrap();
        assert!(matches!(
            r.dynamics(0.0, &[0.0], &[], &mut [0.0]).unwrap_err(),
            Error::Model { .. }
        ));
    }

    #[test]
    fn rational_system_and_its_jacobian() {
        // xdot = (x1 - u) / (1 + x0^2), for both states.
        let (x, u, _) = PolynomialSystem::variables(2, 1);
        let s = PolynomialSystem::continuous(
            "rat",
            2,
            1,
            vec![&x[1] - &u[0], &x[0] * 2.0],
            vec![x[1].clone()],
        )
        .unwrap()
        .with_denominator(1.0 + x[0].pow(2))
        .unwrap();
        let mut xdot = [0.0; 2];
        s.dynamics(0.0, &[0.5, 2.0], &[1.0], &mut xdot).unwrap();
        assert!((xdot[0] - 1.0 / 1.25).abs() < 1e-15);
        assert!((xdot[1] - 1.0 / 1.25).abs() < 1e-15);
        let mut rng = Rng(8);
        for _ in 0..5 {
            fd_check(&s, 0.0, &rng.point(2), &rng.point(1));
        }
    }

    #[test]
    fn constraints_and_validation() {
        let (x, u, t) = PolynomialSystem::variables(2, 1);
        let s = PolynomialSystem::continuous("c", 2, 1, vec![x[1].clone(), -&x[0]], vec![])
            .unwrap()
            .with_constraints(vec![x[0].pow(2) + x[1].pow(2) - 1.0])
            .unwrap();
        let mut phi = [0.0];
        s.constraints(&[0.6, 0.8], &mut phi).unwrap();
        assert!(phi[0].abs() < 1e-15);
        assert_eq!(s.num_constraints(), 1);
        assert!(s.clone().with_constraints(vec![u[0].clone()]).is_err());
        assert!(s.clone().with_constraints(vec![t.clone()]).is_err());
        assert!(PolynomialSystem::continuous("c", 2, 1, vec![x[0].clone()], vec![]).is_err());
        assert!(
            PolynomialSystem::continuous("c", 1, 0, vec![Polynomial::var(3, 2)], vec![]).is_err()
        );
        assert!(PolynomialSystem::discrete(
            "d",
            1,
            0,
            vec![Polynomial::var(1, 0)],
            vec![],
            SampleTime::periodic(0.1)
        )
        .unwrap()
        .with_denominator(Polynomial::constant(1, 2.0))
        .is_err());
    }

    #[test]
    fn discrete_polynomial_system() {
        // Logistic map x+ = r x (1 - x).
        let (x, _, _) = PolynomialSystem::variables(1, 0);
        let f = 3.5 * &x[0] * (1.0 - &x[0]);
        let s = PolynomialSystem::discrete(
            "logistic",
            1,
            0,
            vec![f],
            vec![x[0].clone()],
            SampleTime::periodic(1.0),
        )
        .unwrap();
        assert_eq!(s.num_discrete_states(), 1);
        assert_eq!(s.sample_times().len(), 1);
        let mut next = [0.0];
        s.update(0.0, &[0], &[0.4], &[], &mut next).unwrap();
        assert!((next[0] - 3.5 * 0.4 * 0.6).abs() < 1e-15);
        let (mut dx, mut du) = ([0.0], []);
        s.update_jacobian(0.0, &[0.4], &[], &mut dx, &mut du);
        assert!((dx[0] - 3.5 * (1.0 - 0.8)).abs() < 1e-15);
    }

    fn random_poly_system(
        rng: &mut Rng,
        name: &str,
        nx: usize,
        nu: usize,
        ny: usize,
        feed: bool,
    ) -> PolynomialSystem {
        let (x, u, _) = PolynomialSystem::variables(nx, nu);
        let mut c = || (rng.next() * 4.0).round() / 2.0;
        let f: Vec<Polynomial> = (0..nx)
            .map(|i| {
                let mut p = c() * &x[i] + c() * x[(i + 1) % nx].pow(2);
                for uk in &u {
                    p += &(c() * uk);
                }
                p
            })
            .collect();
        let g: Vec<Polynomial> = (0..ny)
            .map(|i| {
                let mut p = c() * &x[i % nx] * &x[(i + 1) % nx] + c();
                if feed {
                    for uk in &u {
                        p += &(c() * uk.pow(2));
                    }
                }
                p
            })
            .collect();
        PolynomialSystem::continuous(name, nx, nu, f, g).unwrap()
    }

    #[test]
    fn cascade_and_feedback_match_hand_connection() {
        let mut rng = Rng(21);
        let a = random_poly_system(&mut rng, "a", 2, 1, 2, true);
        let b = random_poly_system(&mut rng, "b", 1, 2, 1, true);
        let c = PolynomialSystem::cascade(&a, &b).unwrap();
        assert_eq!((c.num_states(), c.num_inputs(), c.num_outputs()), (3, 1, 1));
        let bn = random_poly_system(&mut rng, "bn", 1, 2, 1, false);
        let f = PolynomialSystem::feedback(&a, &a).unwrap_err();
        assert!(matches!(f, Error::FrameMismatch { .. }));
        // a: 2 outputs, 1 input; feedback partner must have 2 inputs and 1 output: bn.
        let fb = PolynomialSystem::feedback(&a, &bn).unwrap();
        for _ in 0..10 {
            let x = rng.point(3);
            let u = rng.point(1);
            // Cascade by hand.
            let (mut ya, mut xa, mut xb, mut yb) = ([0.0; 2], [0.0; 2], [0.0; 1], [0.0; 1]);
            a.output(0.0, &x[..2], &u, &mut ya).unwrap();
            a.dynamics(0.0, &x[..2], &u, &mut xa).unwrap();
            b.dynamics(0.0, &x[2..], &ya, &mut xb).unwrap();
            b.output(0.0, &x[2..], &ya, &mut yb).unwrap();
            let (mut xc, mut yc) = ([0.0; 3], [0.0; 1]);
            c.dynamics(0.0, &x, &u, &mut xc).unwrap();
            c.output(0.0, &x, &u, &mut yc).unwrap();
            for (h, v) in xa.iter().chain(&xb).zip(&xc) {
                assert!((h - v).abs() < 1e-12);
            }
            assert!((yb[0] - yc[0]).abs() < 1e-12);
            // Feedback by hand (bn has no feedthrough): y2 = g_bn(x2), u1 = u + y2, y1 = g_a(x1, u1).
            let mut y2 = [0.0];
            bn.output(0.0, &x[2..], &[0.0, 0.0], &mut y2).unwrap();
            let u1 = [u[0] + y2[0]];
            let mut y1 = [0.0; 2];
            a.output(0.0, &x[..2], &u1, &mut y1).unwrap();
            a.dynamics(0.0, &x[..2], &u1, &mut xa).unwrap();
            bn.dynamics(0.0, &x[2..], &y1, &mut xb).unwrap();
            let (mut xf, mut yf) = ([0.0; 3], [0.0; 2]);
            fb.dynamics(0.0, &x, &u, &mut xf).unwrap();
            fb.output(0.0, &x, &u, &mut yf).unwrap();
            for (h, v) in xa.iter().chain(&xb).zip(&xf) {
                assert!((h - v).abs() < 1e-12);
            }
            for (h, v) in y1.iter().zip(&yf) {
                assert!((h - v).abs() < 1e-12);
            }
            fd_check(&c, 0.0, &x, &u);
            fd_check(&fb, 0.0, &x, &u);
        }
        // Both with feedthrough: algebraic loop.
        let b2 = random_poly_system(&mut rng, "b2", 1, 2, 1, true);
        assert_eq!(
            PolynomialSystem::feedback(&a, &b2).unwrap_err(),
            Error::AlgebraicLoop {
                systems: vec!["a".into(), "b2".into()]
            }
        );
        // Mass matrices combine block-diagonally.
        let m = massy();
        let k = PolynomialSystem::from_linear(
            &LinearSystem::new(
                "k",
                DMatrix::from_row_slice(1, 1, &[-1.0]),
                DMatrix::from_row_slice(1, 1, &[1.0]),
                DMatrix::from_row_slice(1, 1, &[2.0]),
                DMatrix::from_row_slice(1, 1, &[0.0]),
            )
            .unwrap(),
        );
        let mk = PolynomialSystem::cascade(&m, &k).unwrap();
        assert!(matches!(mk.mass_matrix(), MassMatrix::Full(e) if e.len() == 9));
        fd_check(&mk, 0.3, &[0.1, 0.2, 0.3], &[0.4]);
    }

    #[test]
    fn linear_and_affine_conversions() {
        let lin = LinearSystem::new(
            "lin",
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -0.5]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::from_row_slice(1, 1, &[0.5]),
        )
        .unwrap();
        let p = PolynomialSystem::from_linear(&lin);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        lin.dynamics(0.0, &[0.3, -0.7], &[2.0], &mut a).unwrap();
        p.dynamics(0.0, &[0.3, -0.7], &[2.0], &mut b).unwrap();
        assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15);
        assert!(p.feedthrough(0, 0));
        let back = p.to_affine().unwrap().to_linear().unwrap();
        assert_eq!(back.a(), lin.a());
        assert_eq!(back.d(), lin.d());
        // Polynomial linearization equals the matrices.
        let l = linearize(&p, 0.0, &[0.0, 0.0], &[0.0]).unwrap();
        assert_eq!(l.a(), lin.a());
        assert!(cubic_poly().to_affine().is_err());
        // Constant mass matrix is inverted.
        let (x, _, _) = PolynomialSystem::variables(1, 0);
        let s = PolynomialSystem::continuous("s", 1, 0, vec![4.0 * &x[0] + 2.0], vec![])
            .unwrap()
            .with_denominator(Polynomial::constant(2, 2.0))
            .unwrap();
        let aff = s.to_affine().unwrap();
        assert_eq!(aff.a()[(0, 0)], 2.0);
        assert_eq!(aff.f0()[0], 1.0);
    }
}
