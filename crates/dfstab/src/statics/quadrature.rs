//! The numerical oracle: the fundamental of a static nonlinearity's output by quadrature.
//!
//! Slow and obviously correct, kept to test the closed forms of [`super`]. It knows only the
//! element's time-domain curve ([`StaticNonlinearity::output`]), the state of its periodic steady
//! state at the top of the input, and where the output has kinks or jumps. Over one period
//! `theta in [pi/2, 5 pi/2]` of `x = A sin(theta)` it integrates
//!
//! ```text
//! b1 = (1/pi) int y(theta) sin(theta) dtheta,   a1 = (1/pi) int y(theta) cos(theta) dtheta
//! ```
//!
//! by composite Gauss–Legendre quadrature ([`GAUSS_POINTS`] nodes per panel), with the pieces split at
//! the turning point `theta = 3 pi/2` and at every phase where the output has a kink or a jump, so
//! that the integrand is smooth (analytic) on every panel and the error is at the level of rounding
//! (about `1e-15` relative). Hysteretic elements are run sample after sample from their steady state
//! at `theta = pi/2`, in increasing `theta`, stepping also through every piece boundary (the turning
//! point in particular), so the memory is exact at every node.
//!
//! # References
//!
//! G. H. Golub and J. H. Welsch, "Calculation of Gauss quadrature rules", Math. Comp. 23 (1969) for
//! the rule ([`crate::quadrature`]).

use std::f64::consts::{FRAC_PI_2, PI};

use num_complex::Complex64;

use super::StaticNonlinearity;
use crate::error::{require_positive, Error, Result};
use crate::quadrature::gauss_legendre;

/// Gauss–Legendre nodes per panel. The rule is exact for polynomials of degree `2 * 20 - 1`.
pub const GAUSS_POINTS: usize = 20;

/// Widest panel, in radians of `theta`, for the non-oscillating integrands.
const MAX_PANEL: f64 = 0.5;

/// Largest amplitude the oracle accepts for the sine element, whose integrand oscillates `A/pi`
/// times per radian: the number of panels grows like `A`.
pub const MAX_SINE_AMPLITUDE: f64 = 1e5;

/// The fundamental harmonic of the output, `b1 sin(theta) + a1 cos(theta)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fundamental {
    /// In-phase (sine) coefficient.
    pub b1: f64,
    /// Quadrature (cosine) coefficient; negative for a lagging fundamental.
    pub a1: f64,
}

impl Fundamental {
    /// The describing function `(b1 + j a1) / A` for input amplitude `amplitude`.
    pub fn describing_function(&self, amplitude: f64) -> Complex64 {
        Complex64::new(self.b1, self.a1) / amplitude
    }
}

/// Phases in `(pi/2, 5 pi/2)` where the output of `nl` driven by `A sin(theta)` (in its periodic
/// steady state) has a kink or a jump, from the element's definition alone.
fn phase_breaks(nl: &StaticNonlinearity, a: f64) -> Vec<f64> {
    // Where A sin(theta) = +-level on the period starting at pi/2.
    let crossings = |level: f64| -> Vec<f64> {
        if level.abs() >= a {
            return Vec::new();
        }
        let s = (level / a).asin();
        vec![PI - s, 2.0 * PI + s]
    };
    match *nl {
        StaticNonlinearity::Saturation { breakpoint, .. } => {
            let mut v = crossings(breakpoint);
            v.extend(crossings(-breakpoint));
            v
        }
        StaticNonlinearity::DeadZone { half_width, .. } => {
            let mut v = crossings(half_width);
            v.extend(crossings(-half_width));
            v
        }
        StaticNonlinearity::Relay { .. } => crossings(0.0),
        // Switches to -M falling through -h, to +M rising through +h.
        StaticNonlinearity::RelayHysteresis { half_width, .. } => {
            if half_width > a {
                Vec::new()
            } else {
                let s = (half_width / a).asin();
                vec![PI + s, 2.0 * PI + s]
            }
        }
        // Falling from the top, the output is held at k (A - b) until x = A - 2b; rising from the
        // bottom, held at -k (A - b) until x = -A + 2b.
        StaticNonlinearity::Backlash { half_gap, .. } => {
            if half_gap >= a {
                Vec::new()
            } else {
                let s = ((a - 2.0 * half_gap) / a).asin();
                vec![PI - s, 2.0 * PI - s]
            }
        }
        StaticNonlinearity::Sine | StaticNonlinearity::Polynomial { .. } => Vec::new(),
        // The shaped piecewise-linear elements: where the input crosses a breakpoint.
        _ => nl
            .pieces()
            .map(|p| p.x[..p.n].iter().flat_map(|&x| crossings(x)).collect())
            .unwrap_or_default(),
    }
}

/// The fundamental of the steady-state output of `nl` for the input `x = amplitude * sin(theta)`,
/// by composite Gauss–Legendre quadrature split at the breakpoints (see the module documentation).
///
/// # Errors
///
/// [`Error::InvalidParameter`] for bad parameters or amplitude, and for a relay with hysteresis with
/// `A < h` (no periodic switching: undefined, as for the closed form), and for the sine element
/// with `A > MAX_SINE_AMPLITUDE`.
pub fn fundamental(nl: &StaticNonlinearity, amplitude: f64) -> Result<Fundamental> {
    nl.validate()?;
    let a = require_positive("amplitude", amplitude)?;
    if matches!(nl, StaticNonlinearity::Sine) && a > MAX_SINE_AMPLITUDE {
        return Err(Error::invalid(
            "amplitude",
            a,
            format!(
                "the quadrature of the sine element is limited to A <= {MAX_SINE_AMPLITUDE} \
                 (its cost grows like A)"
            ),
        ));
    }
    let (nodes, weights) = gauss_legendre(GAUSS_POINTS)?;
    // The sine element oscillates about A/pi times per radian at most: keep A * width <= 4.
    let max_width = match nl {
        StaticNonlinearity::Sine => MAX_PANEL.min(4.0 / a),
        _ => MAX_PANEL,
    };
    let start = FRAC_PI_2;
    let end = start + 2.0 * PI;
    let mut edges = vec![start, 3.0 * FRAC_PI_2, end];
    edges.extend(
        phase_breaks(nl, a)
            .into_iter()
            .filter(|t| *t > start && *t < end),
    );
    edges.sort_by(f64::total_cmp);
    edges.dedup();

    let mut y = nl.steady_state_at_top(a)?;
    let (mut b1, mut a1) = (0.0, 0.0);
    for piece in edges.windows(2) {
        let (lo, hi) = (piece[0], piece[1]);
        // Step the memory through the piece's start (the turning point in particular).
        y = nl.step(a * lo.sin(), y);
        let panels = ((hi - lo) / max_width).ceil().max(1.0) as usize;
        let width = (hi - lo) / panels as f64;
        for p in 0..panels {
            let mid = lo + (p as f64 + 0.5) * width;
            let half = 0.5 * width;
            let (mut sb, mut sa) = (0.0, 0.0);
            for (t, w) in nodes.iter().zip(&weights) {
                let theta = mid + half * t;
                let (s, c) = theta.sin_cos();
                y = nl.step(a * s, y);
                sb += w * y * s;
                sa += w * y * c;
            }
            b1 += half * sb;
            a1 += half * sa;
        }
    }
    Ok(Fundamental {
        b1: b1 / PI,
        a1: a1 / PI,
    })
}

/// The describing function `N(A) = (b1 + j a1)/A` by quadrature: [`fundamental`] divided by `A`.
///
/// # Errors
///
/// As [`fundamental`].
///
/// ```
/// use dfstab::statics::{quadrature, StaticNonlinearity};
/// let sat = StaticNonlinearity::Saturation { slope: 1.0, breakpoint: 1.0 };
/// let slow = quadrature::describing_function(&sat, 3.0).unwrap();
/// let fast = sat.describing_function(3.0).unwrap();
/// assert!((slow - fast).norm() < 1e-13);
/// ```
pub fn describing_function(nl: &StaticNonlinearity, amplitude: f64) -> Result<Complex64> {
    Ok(fundamental(nl, amplitude)?.describing_function(amplitude))
}
