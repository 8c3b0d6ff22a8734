//! The paper's vehicle with a rate-limited engine, the worked example of issue 24 (README),
//! shared by its harmonic-balance test (tests/chain_balance.rs) and its exact-orbit test
//! (tests/chain_orbit_vehicle.rs); and the README's chain of a rate limit then a saturation
//! (tests/attractor_chain.rs, tests/chain_balance_unsettled.rs).

use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::statics::StaticNonlinearity;

/// The paper's vehicle (Appendix B, `xi = 0.4`, `wn = 2`, `beta_l = 90`, `a0 = 20`) with a rate
/// limit of 100 deg/s on the engine's command, at rate gain `a1`.
#[allow(dead_code)] // Not every test that includes this file builds the vehicle.
pub fn rate_limited_vehicle(a1: f64) -> Loop {
    dfstab::loopfile::parse(&format!(
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = {a1}\n[engine]\nxi = 0.4\n\
         wn = 2.0\nbeta_limit_deg = 90.0\nrate_limit_deg_s = 100.0\n"
    ))
    .unwrap()
    .build()
    .unwrap()
}

/// A rate limit `rate` then a unit-slope saturation at `limit` (the README's chains section:
/// `rate = 0.5`, `limit = 1`).
#[allow(dead_code)] // Not every test that includes this file builds the chain.
pub fn rate_limit_then_saturation(rate: f64, limit: f64) -> Chain {
    Chain::new(vec![
        Stage::Element(Element::RateLimit { rate }),
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: limit,
            },
        }),
    ])
    .unwrap()
}
