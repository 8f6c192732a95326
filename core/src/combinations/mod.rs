//! Combinations of systems: diagrams of named subsystems, and the two-system shorthands
//! [`cascade`] and [`feedback`].
//!
//! A [`Diagram`] is itself a [`System`](crate::System): its state stacks the parts' states
//! (all discrete states first, then all continuous states, each in part order), its zero
//! crossings, constraints, parameters and sample times are the union of the parts', and its
//! events are dispatched to the parts whose zero crossings fired. So input limits of inner
//! systems keep their zero crossings, hybrid parts keep their guards (the diagram's mode is the
//! product of the parts' modes), stochastic parts keep their noise, and parts with different
//! sample times run together.
//!
//! Frames must match: a connection from an output to an input requires the same coordinate
//! names (a mismatch is [`Error::FrameMismatch`](crate::Error::FrameMismatch) naming both
//! frames). A cycle of direct-feedthrough parts is an
//! [`Error::AlgebraicLoop`](crate::Error::AlgebraicLoop) naming the parts on the cycle.
//!
//! Structure: [`cascade_dyn`] and [`feedback_dyn`] keep the manual's rule for the kind of the
//! result — two linear systems give a [`LinearSystem`](crate::primitives::lti::LinearSystem);
//! otherwise a diagram whose [`SystemKind`] is the least common ancestor of the parts', except
//! that anything combined with a hybrid system is hybrid and anything combined with a
//! stochastic system is stochastic.

mod diagram;
mod structured;

pub use crate::framework::{Structure, SystemKind};
pub use diagram::{cascade, feedback, BlockId, Diagram, DiagramBuilder};
pub use structured::{cascade_dyn, feedback_dyn, StructuredSystem};
#[cfg(test)]
mod tests;
