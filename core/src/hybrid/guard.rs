//! Guards: scalar functions `phi(t, x, u)` of a mode's state that trigger a transition when
//! `phi <= 0`, and their combinators.

use std::fmt;

type GuardFn = dyn Fn(f64, &[f64], &[f64]) -> f64;

/// A guard `phi(t, x, u)`: the transition it belongs to triggers when `phi` goes from `> 0`
/// to `<= 0`. `x` is the state of the mode the transition leaves (that mode's own
/// `[x_d; x_c]`, not the hybrid system's state).
///
/// Guards compose as in Drake's `andGuards` / `notGuard`:
///
/// - `a.and(b)` is `max(phi_a, phi_b)`: `<= 0` exactly when both are;
/// - `a.or(b)` is `min(phi_a, phi_b)`: `<= 0` when either is;
/// - `a.not()` (or `!a`) is `-phi_a`: `<= 0` when `phi_a >= 0` (the boundary `phi_a = 0`
///   belongs to both a guard and its negation).
///
/// Max and min of continuous functions are continuous, so a combined guard is located by the
/// simulator's root finder like a plain one (its kinks are harmless for bracketing).
///
/// ```
/// use drake_core::hybrid::Guard;
/// // The bouncing ball's guard: q - r <= 0 and qdot <= 0, with r = 1.
/// let g = Guard::state_below(0, 1.0).and(Guard::state_below(1, 0.0));
/// assert_eq!(g.eval(0.0, &[0.5, -2.0], &[]), -0.5); // both hold: triggered
/// assert!(g.eval(0.0, &[0.5, 2.0], &[]) > 0.0); // moving up: not triggered
/// assert!(g.describe().contains("and"));
/// ```
pub struct Guard(Node);

enum Node {
    Fn {
        label: String,
        f: Box<GuardFn>,
    },
    /// `x[i] - c` (`above`: `c - x[i]`), evaluated without a call through a box: the common
    /// guards of the examples (a ball's height, a joint's limit). `HybridSystem::add_transition`
    /// refuses an `i` past the mode's state ([`Guard::max_state_index`]); evaluated on a
    /// shorter `x` by hand, the guard is NaN.
    State {
        label: String,
        i: usize,
        c: f64,
        above: bool,
    },
    And(Vec<Guard>),
    Or(Vec<Guard>),
    Not(Box<Guard>),
}

impl Guard {
    /// A guard from a function `phi(t, x, u)` (triggers when `phi <= 0`).
    pub fn new(f: impl Fn(f64, &[f64], &[f64]) -> f64 + 'static) -> Guard {
        Guard(Node::Fn {
            label: "phi".into(),
            f: Box::new(f),
        })
    }

    /// `x[i] - c`: triggers when state element `i` of the mode falls to `c` or below.
    pub fn state_below(i: usize, c: f64) -> Guard {
        Guard(Node::State {
            label: format!("x[{i}] - {c}"),
            i,
            c,
            above: false,
        })
    }

    /// `c - x[i]`: triggers when state element `i` of the mode rises to `c` or above.
    pub fn state_above(i: usize, c: f64) -> Guard {
        Guard(Node::State {
            label: format!("{c} - x[{i}]"),
            i,
            c,
            above: true,
        })
    }

    /// `t_c - t`: triggers when time reaches `t_c`.
    pub fn time_reaches(tc: f64) -> Guard {
        Guard::new(move |t, _, _| tc - t).labeled(format!("{tc} - t"))
    }

    /// Gives a plain guard a label (used in descriptions and error messages); combinations
    /// keep the labels of their parts and ignore this.
    pub fn labeled(mut self, label: impl Into<String>) -> Guard {
        if let Node::Fn { label: l, .. } | Node::State { label: l, .. } = &mut self.0 {
            *l = label.into();
        }
        self
    }

    /// Both guards: `max(phi_self, phi_other)`.
    pub fn and(self, other: Guard) -> Guard {
        let mut parts = match self.0 {
            Node::And(p) => p,
            n => vec![Guard(n)],
        };
        match other.0 {
            Node::And(p) => parts.extend(p),
            n => parts.push(Guard(n)),
        }
        Guard(Node::And(parts))
    }

    /// Either guard: `min(phi_self, phi_other)`.
    pub fn or(self, other: Guard) -> Guard {
        let mut parts = match self.0 {
            Node::Or(p) => p,
            n => vec![Guard(n)],
        };
        match other.0 {
            Node::Or(p) => parts.extend(p),
            n => parts.push(Guard(n)),
        }
        Guard(Node::Or(parts))
    }

    /// The negation: `-phi_self` (a double negation cancels).
    #[allow(clippy::should_implement_trait)]
    pub fn not(self) -> Guard {
        match self.0 {
            Node::Not(g) => *g,
            n => Guard(Node::Not(Box::new(Guard(n)))),
        }
    }

    /// Evaluates `phi(t, x, u)`.
    #[inline]
    pub fn eval(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        match &self.0 {
            Node::And(p) => p
                .iter()
                .map(|g| g.eval_part(t, x, u))
                .fold(f64::NEG_INFINITY, f64::max),
            Node::Or(p) => p
                .iter()
                .map(|g| g.eval_part(t, x, u))
                .fold(f64::INFINITY, f64::min),
            Node::Not(g) => -g.eval_part(t, x, u),
            _ => self.eval_part(t, x, u),
        }
    }

    /// A part of a combination: plain guards inline, combinations through
    /// [`eval`](Self::eval) (out of line: it recurses).
    #[inline(always)]
    fn eval_part(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        match &self.0 {
            Node::Fn { f, .. } => f(t, x, u),
            &Node::State { i, c, above, .. } => match x.get(i) {
                Some(&xi) if above => c - xi,
                Some(&xi) => xi - c,
                None => f64::NAN,
            },
            _ => self.eval_nested(t, x, u),
        }
    }

    #[inline(never)]
    fn eval_nested(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        self.eval(t, x, u)
    }

    /// The largest mode-state index a [`state_below`](Self::state_below) /
    /// [`state_above`](Self::state_above) part reads (`None` if none does; a closure's reads
    /// are not known).
    pub fn max_state_index(&self) -> Option<usize> {
        match &self.0 {
            Node::State { i, .. } => Some(*i),
            Node::Fn { .. } => None,
            Node::And(p) | Node::Or(p) => p.iter().filter_map(Guard::max_state_index).max(),
            Node::Not(g) => g.max_state_index(),
        }
    }

    /// Whether the guard holds (`phi(t, x, u) <= 0`).
    pub fn holds(&self, t: f64, x: &[f64], u: &[f64]) -> bool {
        self.eval(t, x, u) <= 0.0
    }

    /// A description of the guard's structure, e.g. `and(x[0] - 1, x[1] - 0)`.
    pub fn describe(&self) -> String {
        match &self.0 {
            Node::Fn { label, .. } | Node::State { label, .. } => label.clone(),
            Node::And(p) => format!(
                "and({})",
                p.iter()
                    .map(|g| g.describe())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Node::Or(p) => format!(
                "or({})",
                p.iter()
                    .map(|g| g.describe())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Node::Not(g) => format!("not({})", g.describe()),
        }
    }
}

impl std::ops::Not for Guard {
    type Output = Guard;
    fn not(self) -> Guard {
        Guard::not(self)
    }
}

impl fmt::Debug for Guard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Guard({})", self.describe())
    }
}

impl<F: Fn(f64, &[f64], &[f64]) -> f64 + 'static> From<F> for Guard {
    fn from(f: F) -> Guard {
        Guard::new(f)
    }
}
