//! The rings of the ring tests (tests/ring.rs, tests/ring_time.rs): elements, blocks, the ring
//! `e0 -> first -> 1/(s+1) -> second -> k/(s(s+2)) -> -e0` and the saturation's closed-form
//! describing function.

use std::f64::consts::PI;

use dfstab::nonlinearity::{Block, Chain, Element, Ring};
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;

pub fn sat(d: f64) -> Element {
    Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: d,
        },
    }
}

pub fn dead_zone(d: f64) -> Element {
    Element::Static {
        element: StaticNonlinearity::DeadZone {
            slope: 1.0,
            half_width: d,
        },
    }
}

pub fn nl(e: Element) -> Block {
    Block::Nonlinear(Chain::from(e))
}

/// `num/den`, coefficients ascending.
pub fn lin(num: &[f64], den: &[f64]) -> Block {
    Block::Linear(Tf {
        num: Poly::new(num.to_vec()),
        den: Poly::new(den.to_vec()),
    })
}

/// The closed-form describing function of a unit-slope saturation at `d`.
pub fn n_sat(d: f64, a: f64) -> f64 {
    if a <= d {
        1.0
    } else {
        let r = d / a;
        2.0 / PI * (r.asin() + r * (1.0 - r * r).sqrt())
    }
}

/// The ring `e0 -> first -> 1/(s+1) -> second -> k/(s (s+2)) -> -e0`.
pub fn ring(first: Element, second: Element) -> Ring {
    Ring::new(vec![
        nl(first),
        lin(&[1.0], &[1.0, 1.0]),
        nl(second),
        lin(&[1.0], &[0.0, 2.0, 1.0]),
    ])
    .unwrap()
}
