//! The loop with a rising-then-falling element whose exact orbits are born in a fold (the exact
//! margins' fold tests, with and without a delay).

use dfstab::feedback::Loop;
use dfstab::margins::{EndOrbit, ExactEvent, ExactSearch};
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::shapes::Coefficients;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;

/// `L = 12 g/(s (s + 1)(s + 3))` (`|L(j sqrt 3)| = g`, phase -180 deg there) with the element
/// `y = 0.1 x + 0.04 x^3 - 0.0008 x^5`: its small-signal gain 0.1 puts the equilibrium's
/// crossing at `g = 10`; its describing function `N = 0.1 + 0.03 A^2 - 0.0005 A^4` rises to
/// `0.55` at `A = sqrt 30` and falls, so the orbits are born in a smooth fold near
/// `g = 1 / 0.55`: a stable orbit above it (`N` falling) and an unstable one below it, which
/// shrinks to the equilibrium at the crossing.
pub fn rising(g: f64) -> Loop {
    let den =
        &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![1.0, 1.0])) * &Poly::new(vec![3.0, 1.0]);
    Loop::siso(
        &Tf::new(Poly::constant(12.0 * g), den).unwrap(),
        Element::Static {
            element: StaticNonlinearity::Polynomial {
                coefficients: Coefficients::new(&[0.0, 0.1, 0.0, 0.04, 0.0, -0.0008]).unwrap(),
                input_offset: 0.0,
                output_offset: 0.0,
            },
        },
        "k",
        1.0,
    )
    .unwrap()
}

/// The value, event, end orbit and bracket of a search that ended at an event with an orbit
/// (panics otherwise: the fold tests expect one).
pub fn event(s: &ExactSearch) -> (f64, ExactEvent, EndOrbit, f64) {
    match s {
        ExactSearch::Event {
            value,
            event,
            orbit: Some(o),
            bracket,
            ..
        } => (*value, *event, o.clone(), *bracket),
        other => panic!("{other:?}"),
    }
}
