//! Chains built from elements, and the unit-slope saturation they are made of, shared by the
//! chain margin and delayed-chain tests (tests/margins_chain.rs, tests/time_delay_chain.rs).

use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::statics::StaticNonlinearity;

/// A unit-slope saturation at `limit`.
pub fn sat(limit: f64) -> Element {
    Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: limit,
        },
    }
}

/// The chain of `stages`, in order.
pub fn chain(stages: &[Element]) -> Chain {
    Chain::new(stages.iter().map(|e| Stage::Element(*e)).collect()).unwrap()
}
