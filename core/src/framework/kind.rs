//! System kinds: structure (linear, affine, polynomial, general), hybrid, stochastic.

/// The structure a system has, from the most to the least special.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Default, Hash)]
pub enum Structure {
    /// Linear time-invariant (`xdot = Ax + Bu`, `y = Cx + Du`).
    Linear,
    /// Affine (`xdot = Ax + Bu + f0`, `y = Cx + Du + y0`).
    Affine,
    /// Polynomial dynamics and output.
    Polynomial,
    /// Anything else (the manual's `DrakeSystem`).
    #[default]
    General,
}

/// What kind of system a system is: its structure, and whether it is hybrid or stochastic.
///
/// Combining two systems gives the least common ancestor of their structures, except that a
/// combination with a hybrid system is hybrid and one with a stochastic system is stochastic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub struct SystemKind {
    /// The structure.
    pub structure: Structure,
    /// Has modes, guards and transitions.
    pub hybrid: bool,
    /// Driven by noise.
    pub stochastic: bool,
}

impl SystemKind {
    /// A plain (general, deterministic, non-hybrid) kind.
    pub const GENERAL: SystemKind = SystemKind {
        structure: Structure::General,
        hybrid: false,
        stochastic: false,
    };
    /// A linear kind.
    pub const LINEAR: SystemKind = SystemKind {
        structure: Structure::Linear,
        hybrid: false,
        stochastic: false,
    };

    /// The kind of a combination of `self` and `other`.
    pub fn combine(self, other: SystemKind) -> SystemKind {
        let hybrid = self.hybrid || other.hybrid;
        let stochastic = self.stochastic || other.stochastic;
        let structure = if hybrid || stochastic {
            Structure::General
        } else {
            self.structure.max(other.structure)
        };
        SystemKind {
            structure,
            hybrid,
            stochastic,
        }
    }
}
