//! The dual-input describing function of every memoryless static element (a bias plus a
//! sinusoid, [`DualInput`]), the checks and curves of the shaped elements of [`super::shapes`],
//! and offsets on every element that takes them ([`StaticNonlinearity::with_offsets`]).
//!
//! Closed forms ([`super::shapes`]) for every piecewise-linear element (saturation, dead zone,
//! relay, three-level relay, asymmetric saturation, table) and the polynomial; the sine element
//! by composite Gauss–Legendre quadrature ([`super::quadrature`]'s rule, panels of at
//! most `min(0.5, 4/A)` rad, accurate to about `1e-15` relative since the integrand is analytic).
//! The hysteretic elements (relay with hysteresis, backlash) have no dual-input describing
//! function here (refused by name).

// Exact comparisons are intended: oddness and kinks are properties of the exact parameters.
#![allow(clippy::float_cmp)]

use std::f64::consts::PI;

use super::shapes::{
    asymmetric_pieces, polynomial_dual, table_pieces, three_level_pieces, DualInput, Pieces,
};
use super::StaticNonlinearity;
use crate::error::{require_finite, require_positive, Error, Result};

impl StaticNonlinearity {
    /// The checks of the shaped elements (called by [`StaticNonlinearity::validate`]).
    pub(crate) fn validate_shape(&self) -> Result<()> {
        match *self {
            StaticNonlinearity::Table { .. } => {}
            StaticNonlinearity::Polynomial {
                input_offset,
                output_offset,
                ..
            } => check_offsets(input_offset, output_offset)?,
            StaticNonlinearity::ThreeLevelRelay {
                level,
                half_width,
                input_offset,
                output_offset,
            } => {
                require_positive("level", level)?;
                require_positive("half_width", half_width)?;
                check_offsets(input_offset, output_offset)?;
            }
            StaticNonlinearity::AsymmetricSaturation {
                slope,
                lower,
                upper,
                input_offset,
                output_offset,
            } => {
                require_positive("slope", slope)?;
                require_finite("lower", lower)?;
                require_finite("upper", upper)?;
                if lower >= upper {
                    return Err(Error::invalid(
                        "lower",
                        lower,
                        format!("must be below upper ({upper})"),
                    ));
                }
                if !(lower / slope).is_finite() || !(upper / slope).is_finite() {
                    return Err(Error::invalid(
                        "slope",
                        slope,
                        "must leave the breakpoints lower/slope and upper/slope finite",
                    ));
                }
                check_offsets(input_offset, output_offset)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The curve of a memoryless piecewise-linear element (saturation, dead zone, relay, and the
    /// shaped ones but the polynomial); `None` for the others.
    pub(crate) fn pieces(&self) -> Option<Pieces> {
        Some(match *self {
            StaticNonlinearity::Saturation { slope, breakpoint } => {
                asymmetric_pieces(slope, -slope * breakpoint, slope * breakpoint, 0.0, 0.0)
            }
            StaticNonlinearity::DeadZone { slope, half_width } => {
                if half_width == 0.0 {
                    Pieces::new(&[], &[(slope, 0.0, 0.0)])
                } else {
                    Pieces::new(
                        &[-half_width, half_width],
                        &[
                            (slope, -half_width, 0.0),
                            (0.0, 0.0, 0.0),
                            (slope, half_width, 0.0),
                        ],
                    )
                }
            }
            StaticNonlinearity::Relay { level } => {
                Pieces::new(&[0.0], &[(0.0, 0.0, -level), (0.0, 0.0, level)])
            }
            StaticNonlinearity::Table { points } => table_pieces(&points),
            StaticNonlinearity::ThreeLevelRelay {
                level,
                half_width,
                input_offset,
                output_offset,
            } => three_level_pieces(level, half_width, input_offset, output_offset),
            StaticNonlinearity::AsymmetricSaturation {
                slope,
                lower,
                upper,
                input_offset,
                output_offset,
            } => asymmetric_pieces(slope, lower, upper, input_offset, output_offset),
            _ => return None,
        })
    }

    /// The output of a shaped element at `x` (memoryless).
    pub(crate) fn shape_value(&self, x: f64) -> f64 {
        match *self {
            StaticNonlinearity::Polynomial {
                coefficients,
                input_offset,
                output_offset,
            } => coefficients.value(x + input_offset) + output_offset,
            _ => self.pieces().map_or(f64::NAN, |p| p.value(x)),
        }
    }

    /// Whether the output is the same for `x` and `-x` up to sign (an odd curve): such an element
    /// has symmetric (unbiased) cycles around a loop with no constant input.
    pub fn is_odd(&self) -> bool {
        match *self {
            StaticNonlinearity::Polynomial {
                coefficients,
                input_offset,
                output_offset,
            } => {
                input_offset == 0.0
                    && output_offset == 0.0
                    && coefficients.as_slice().iter().step_by(2).all(|&c| c == 0.0)
            }
            StaticNonlinearity::Table { points } => {
                let p = points.points();
                let n = p.len();
                // Odd about the origin: mirrored points (or a line through it).
                let line = n == 2 && (p[0].1 * p[1].0 - p[1].1 * p[0].0) == 0.0;
                line || (0..n).all(|i| p[i].0 == -p[n - 1 - i].0 && p[i].1 == -p[n - 1 - i].1)
            }
            StaticNonlinearity::ThreeLevelRelay {
                input_offset,
                output_offset,
                ..
            } => input_offset == 0.0 && output_offset == 0.0,
            StaticNonlinearity::AsymmetricSaturation {
                lower,
                upper,
                input_offset,
                output_offset,
                ..
            } => lower == -upper && input_offset == 0.0 && output_offset == 0.0,
            _ => true,
        }
    }

    /// The slope of the curve at `x = 0` of a shaped element, for the loop linearised about
    /// the origin.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `nonlinearity` when the origin is not an equilibrium
    /// (`y(0) != 0`) or the curve has a kink or a jump there (no small-signal gain).
    pub fn small_signal_gain(&self) -> Result<f64> {
        let y0 = self.shape_value(0.0);
        if y0 != 0.0 {
            return Err(Error::invalid(
                "nonlinearity",
                y0,
                format!(
                    "the {}'s output at 0 is {y0}, not 0: the origin is no equilibrium, so the loop linearised about it is not defined (biased harmonic balance and the time domain still apply)",
                    self.kind()
                ),
            ));
        }
        if let StaticNonlinearity::Polynomial {
            coefficients,
            input_offset,
            ..
        } = *self
        {
            return Ok(coefficients.derivative(input_offset));
        }
        let Some(p) = self.pieces() else {
            return Ok(1.0);
        };
        let i = p.index(0.0);
        if i > 0 && p.x[i - 1] == 0.0 && p.piece[i - 1].0 != p.piece[i].0 {
            return Err(Error::invalid(
                "nonlinearity",
                0.0,
                format!(
                    "the {} has a kink at 0: no small-signal gain, so the linear loop is not defined",
                    self.kind()
                ),
            ));
        }
        Ok(p.piece[i].0)
    }

    /// A typical input amplitude of a shaped element for the search box of harmonic balance:
    /// the largest breakpoint magnitude (1 when there is none).
    pub(crate) fn amplitude_scale(&self) -> f64 {
        self.pieces()
            .map(|p| p.x[..p.n].iter().fold(0.0f64, |m, x| m.max(x.abs())))
            .filter(|m| *m > 0.0)
            .unwrap_or(1.0)
    }

    /// The dual-input describing function at bias `B` and amplitude `A > 0` of the input
    /// `x = B + A sin(theta)`: the output's mean and its fundamental's gain (module docs).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] for bad parameters, a non-finite `bias`, an amplitude that is
    /// not finite and `> 0`, and for the hysteretic elements (named as `nonlinearity`).
    ///
    /// ```
    /// use dfstab::statics::StaticNonlinearity;
    /// let sat = StaticNonlinearity::Saturation { slope: 1.0, breakpoint: 1.0 };
    /// let d = sat.dual_input(0.0, 2.0).unwrap();
    /// assert!(d.mean.abs() < 1e-15);
    /// assert!((d.gain - sat.describing_function(2.0).unwrap().re).abs() < 1e-15);
    /// ```
    pub fn dual_input(&self, bias: f64, amplitude: f64) -> Result<DualInput> {
        self.validate()?;
        let b = require_finite("bias", bias)?;
        let a = require_positive("amplitude", amplitude)?;
        if let Some(p) = self.pieces() {
            return Ok(p.dual(b, a));
        }
        match *self {
            StaticNonlinearity::Polynomial {
                coefficients,
                input_offset,
                output_offset,
            } => Ok(polynomial_dual(
                &coefficients,
                input_offset,
                output_offset,
                b,
                a,
            )),
            StaticNonlinearity::Sine => sine_dual(b, a),
            _ => Err(Error::invalid(
                "nonlinearity",
                f64::NAN,
                format!(
                    "a {} has memory: its dual-input describing function (bias plus sinusoid) is not available",
                    self.kind()
                ),
            )),
        }
    }

    /// The element with `input_offset` added to its input and `output_offset` to its output.
    /// Saturation becomes an asymmetric saturation, a dead zone a table; the shaped elements take
    /// the offsets in their own fields (a table in its points).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `input_offset` or `output_offset` when not finite, or
    /// when the element takes no offsets (relay, relay with hysteresis, backlash, sine: their
    /// models are written for the origin), and the element's own checks.
    pub fn with_offsets(&self, input_offset: f64, output_offset: f64) -> Result<Self> {
        check_offsets(input_offset, output_offset)?;
        self.validate()?;
        if input_offset == 0.0 && output_offset == 0.0 {
            return Ok(*self);
        }
        let out = match *self {
            StaticNonlinearity::Saturation { slope, breakpoint } => {
                StaticNonlinearity::AsymmetricSaturation {
                    slope,
                    lower: -slope * breakpoint,
                    upper: slope * breakpoint,
                    input_offset,
                    output_offset,
                }
            }
            StaticNonlinearity::DeadZone { slope, half_width } => {
                let w = half_width;
                let pts: Vec<(f64, f64)> = if w > 0.0 {
                    vec![(-w - 1.0, -slope), (-w, 0.0), (w, 0.0), (w + 1.0, slope)]
                } else {
                    vec![(-1.0, -slope), (1.0, slope)]
                };
                StaticNonlinearity::Table {
                    points: super::shapes::Table::new(&pts)?
                        .shifted(input_offset, output_offset)?,
                }
            }
            StaticNonlinearity::Table { points } => StaticNonlinearity::Table {
                points: points.shifted(input_offset, output_offset)?,
            },
            StaticNonlinearity::Polynomial {
                coefficients,
                input_offset: i0,
                output_offset: o0,
            } => StaticNonlinearity::Polynomial {
                coefficients,
                input_offset: i0 + input_offset,
                output_offset: o0 + output_offset,
            },
            StaticNonlinearity::ThreeLevelRelay {
                level,
                half_width,
                input_offset: i0,
                output_offset: o0,
            } => StaticNonlinearity::ThreeLevelRelay {
                level,
                half_width,
                input_offset: i0 + input_offset,
                output_offset: o0 + output_offset,
            },
            StaticNonlinearity::AsymmetricSaturation {
                slope,
                lower,
                upper,
                input_offset: i0,
                output_offset: o0,
            } => StaticNonlinearity::AsymmetricSaturation {
                slope,
                lower,
                upper,
                input_offset: i0 + input_offset,
                output_offset: o0 + output_offset,
            },
            other => {
                let name = if input_offset != 0.0 {
                    "input_offset"
                } else {
                    "output_offset"
                };
                let value = if input_offset != 0.0 {
                    input_offset
                } else {
                    output_offset
                };
                return Err(Error::invalid(
                    name,
                    value,
                    format!(
                        "a {} takes no offsets (saturation, dead-zone, table, polynomial, three-level-relay and asymmetric-saturation do)",
                        other.kind()
                    ),
                ));
            }
        };
        out.validate()?;
        Ok(out)
    }
}

/// Offsets must be finite.
fn check_offsets(input_offset: f64, output_offset: f64) -> Result<()> {
    require_finite("input_offset", input_offset)?;
    require_finite("output_offset", output_offset)?;
    Ok(())
}

/// `sin(B + A sin theta)`: mean and fundamental gain by composite Gauss–Legendre quadrature.
fn sine_dual(b: f64, a: f64) -> Result<DualInput> {
    if a > super::quadrature::MAX_SINE_AMPLITUDE {
        return Err(Error::invalid(
            "amplitude",
            a,
            format!(
                "the sine element's dual-input describing function is limited to A <= {} (its cost grows like A)",
                super::quadrature::MAX_SINE_AMPLITUDE
            ),
        ));
    }
    let (nodes, weights) = crate::quadrature::gauss_legendre(super::quadrature::GAUSS_POINTS)?;
    let panels = (2.0 * PI / 0.5f64.min(4.0 / a)).ceil() as usize;
    let width = 2.0 * PI / panels as f64;
    let (mut m, mut g) = (0.0, 0.0);
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * width;
        for (t, w) in nodes.iter().zip(&weights) {
            let th = mid + 0.5 * width * t;
            let s = th.sin();
            let y = (b + a * s).sin();
            m += w * y;
            g += w * y * s;
        }
    }
    let scale = 0.5 * width / (2.0 * PI);
    Ok(DualInput {
        mean: m * scale,
        gain: 2.0 * g * scale / a,
        gain_im: 0.0,
    })
}
