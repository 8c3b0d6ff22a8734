//! The loop both margin tests use (tests/time_margins.rs, tests/exact_margins.rs): a saturation
//! the disturbance never reaches, so every margin of the loop with its element is the linear one.

use dfstab::feedback::Loop;
use dfstab::margins::TimeSearch;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;

/// `L = 4/(s (s + 1)(s + 3)) e^{-s tau}` with a saturation at 10 (never reached at amplitude 1).
pub fn inactive(tau: f64) -> Loop {
    let den =
        &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![1.0, 1.0])) * &Poly::new(vec![3.0, 1.0]);
    Loop::siso(
        &Tf::new(Poly::constant(4.0), den).unwrap(),
        Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 10.0,
            },
        },
        "k",
        1.0,
    )
    .unwrap()
    .with_delay(tau)
    .unwrap()
}

/// A bracketed time-domain margin: `(value, settles, unsettled)`.
pub fn bracket(s: &TimeSearch) -> (f64, f64, f64) {
    match s {
        TimeSearch::Bracket {
            value,
            settles,
            unsettled,
            ..
        } => (*value, *settles, *unsettled),
        other => panic!("{other:?}"),
    }
}
