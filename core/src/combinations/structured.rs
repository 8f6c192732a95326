//! The structure-preserving combinations, and typed access to a system's structured form.

use super::diagram::{cascade, feedback};
use crate::error::Result;
use crate::framework::{structured_as, System};
use crate::polynomial::PolynomialSystem;
use crate::primitives::affine::AffineSystem;
use crate::primitives::lti::LinearSystem;

/// Typed access to the structured forms a system offers through
/// [`System::structured`]: `sys.as_linear()`, `sys.as_affine()`, `sys.as_polynomial()`.
/// Implemented for every system (`Box<dyn System>`, references and `Arc`s included).
///
/// Each form answers only for itself: a [`LinearSystem`] is not an [`AffineSystem`] here
/// (convert with `AffineSystem::from`).
pub trait StructuredSystem: System {
    /// This system as a [`LinearSystem`] when it is one.
    fn as_linear(&self) -> Option<&LinearSystem> {
        structured_as(self)
    }
    /// This system as an [`AffineSystem`] when it is one.
    fn as_affine(&self) -> Option<&AffineSystem> {
        structured_as(self)
    }
    /// This system as a [`PolynomialSystem`] when it is one.
    fn as_polynomial(&self) -> Option<&PolynomialSystem> {
        structured_as(self)
    }
}

impl<S: System + ?Sized> StructuredSystem for S {}

/// The structured form two systems share, if any: both linear, both affine (or linear), or
/// both polynomial (or affine, or linear).
enum Common {
    Linear(LinearSystem, LinearSystem),
    Affine(AffineSystem, AffineSystem),
    Polynomial(Box<(PolynomialSystem, PolynomialSystem)>),
}

fn common(a: &dyn System, b: &dyn System) -> Option<Common> {
    if let (Some(la), Some(lb)) = (a.as_linear(), b.as_linear()) {
        return Some(Common::Linear(la.clone(), lb.clone()));
    }
    let affine = |s: &dyn System| {
        s.as_affine()
            .cloned()
            .or_else(|| s.as_linear().map(|l| AffineSystem::from(l.clone())))
    };
    if let (Some(fa), Some(fb)) = (affine(a), affine(b)) {
        return Some(Common::Affine(fa, fb));
    }
    let poly = |s: &dyn System| {
        s.as_polynomial()
            .cloned()
            .or_else(|| affine(s).map(|f| PolynomialSystem::from_affine(&f)))
    };
    if let (Some(pa), Some(pb)) = (poly(a), poly(b)) {
        return Some(Common::Polynomial(Box::new((pa, pb))));
    }
    None
}

/// Cascade that keeps structure: two linear systems give a [`LinearSystem`], linear or affine
/// ones an [`AffineSystem`], polynomial (or simpler) ones a [`PolynomialSystem`]; anything else
/// a [`Diagram`](super::Diagram) of the combined kind.
pub fn cascade_dyn(a: Box<dyn System>, b: Box<dyn System>) -> Result<Box<dyn System>> {
    Ok(match common(a.as_ref(), b.as_ref()) {
        Some(Common::Linear(a, b)) => Box::new(LinearSystem::cascade(&a, &b)?),
        Some(Common::Affine(a, b)) => Box::new(AffineSystem::cascade(&a, &b)?),
        Some(Common::Polynomial(p)) => Box::new(PolynomialSystem::cascade(&p.0, &p.1)?),
        None => Box::new(cascade(a, b)?),
    })
}

/// Feedback that keeps structure (see [`cascade_dyn`]); Drake's positive-feedback convention.
pub fn feedback_dyn(a: Box<dyn System>, b: Box<dyn System>) -> Result<Box<dyn System>> {
    Ok(match common(a.as_ref(), b.as_ref()) {
        Some(Common::Linear(a, b)) => Box::new(LinearSystem::feedback(&a, &b)?),
        Some(Common::Affine(a, b)) => Box::new(AffineSystem::feedback(&a, &b)?),
        Some(Common::Polynomial(p)) => Box::new(PolynomialSystem::feedback(&p.0, &p.1)?),
        None => Box::new(feedback(a, b)?),
    })
}
