//! Static elements of any shape: a table, a polynomial, the three-level relay and the asymmetric
//! saturation, with input and output offsets, and their describing functions in closed form.
//!
//! # The elements
//!
//! | element | curve `y(x)` | parameters |
//! | --- | --- | --- |
//! | `table` | piecewise linear through `(x_i, y_i)`, `x_i` strictly increasing, extended by its end slopes | 2 to [`MAX_TABLE_POINTS`] points |
//! | `polynomial` | `sum_k c_k (x + c_in)^k + c_out` | 1 to `MAX_POLYNOMIAL_DEGREE + 1` coefficients `c_0, c_1, ...` |
//! | `three-level-relay` | `0` for `|x + c_in| < d`, `+-M` beyond, plus `c_out` | level `M > 0`, half-width `d > 0` |
//! | `asymmetric-saturation` | `clamp(k (x + c_in), lower, upper) + c_out` | slope `k > 0`, output limits `lower < upper` |
//!
//! `c_in` (`input_offset`) is added to the input before the element and `c_out` (`output_offset`)
//! to its output. A table carries its offsets in its points ([`Table::shifted`]).
//!
//! # Describing functions: the dual-input describing function
//!
//! For the input `x = B + A sin(theta)` (bias `B`, amplitude `A > 0`) the output's mean `F0(B, A)`
//! and the gain `N_A(B, A) = b1/A` of its fundamental (`b1 = (1/pi) int y sin(theta) dtheta`; the
//! cosine part is zero for every memoryless element) are [`DualInput`]; the sinusoidal-input
//! describing function is `N(A) = N_A(0, A)`.
//!
//! A piecewise-linear curve with breakpoints `x_i` (slope change `ds_i`, jump `J_i` at `x_i`) is
//! `y = y_0 + s_0 (x - x_0) + sum_i [ds_i max(x - x_i, 0) + J_i H(x - x_i)]`, and each piece has a
//! closed form in `u_i = (x_i - B)/A` (for `|u| < 1`; the limits outside):
//!
//! ```text
//! ramp:  N_A = 1/2 - (asin u + u sqrt(1-u^2))/pi,    F0 = A (sqrt(1-u^2) - u (pi/2 - asin u))/pi
//! step:  N_A = 2 sqrt(1-u^2)/(pi A),                  F0 = 1/2 - asin(u)/pi
//! ```
//!
//! so the saturation, the dead zone, the three-level relay (`4M/(pi A) sqrt(1-(d/A)^2)` at
//! `B = 0`), the asymmetric saturation and every table have closed forms. A polynomial's terms
//! expand binomially, with the moments `E[sin^j] = binom(j, j/2)/2^j` (`j` even, else 0): at
//! `B = 0` the odd term `c_k x^k` gives `c_k A^(k-1) binom(k, (k-1)/2)/2^(k-1)` and the even ones
//! nothing.
//!
//! # References
//!
//! A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and Nonlinear System
//! Design*, McGraw-Hill, 1968: chapter 2 (piecewise-linear elements as sums of simple pieces) and
//! chapter 6 (the dual-input describing function, a bias plus a sinusoid).

use std::f64::consts::PI;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{Error, Result};

/// Most points a [`Table`] holds (the bound keeps elements `Copy`).
pub const MAX_TABLE_POINTS: usize = 16;

/// Highest degree a [`Coefficients`] polynomial may have (the bound keeps elements `Copy`).
pub const MAX_POLYNOMIAL_DEGREE: usize = 15;

/// Most breakpoints of a piecewise-linear element.
pub(crate) const MAX_BREAKS: usize = MAX_TABLE_POINTS;

/// The points `(x_i, y_i)` of a table element, `x_i` strictly increasing, 2 to
/// [`MAX_TABLE_POINTS`] of them; built only by [`Table::new`], which checks them. Serialized as
/// a list of `[x, y]` pairs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    len: u8,
    x: [f64; MAX_TABLE_POINTS],
    y: [f64; MAX_TABLE_POINTS],
}

impl Table {
    /// The table through `points`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `points`: fewer than 2 or more than
    /// [`MAX_TABLE_POINTS`] points, a non-finite coordinate, or inputs not strictly increasing.
    ///
    /// ```
    /// use dfstab::statics::shapes::Table;
    /// assert!(Table::new(&[(0.0, 0.0), (1.0, 2.0)]).is_ok());
    /// assert!(Table::new(&[(0.0, 0.0), (0.0, 2.0)]).is_err()); // not increasing
    /// ```
    pub fn new(points: &[(f64, f64)]) -> Result<Self> {
        let n = points.len();
        if !(2..=MAX_TABLE_POINTS).contains(&n) {
            return Err(Error::invalid(
                "points",
                n as f64,
                format!("a table needs 2 to {MAX_TABLE_POINTS} (input, output) points"),
            ));
        }
        let mut t = Table {
            len: n as u8,
            x: [0.0; MAX_TABLE_POINTS],
            y: [0.0; MAX_TABLE_POINTS],
        };
        for (i, &(x, y)) in points.iter().enumerate() {
            for (what, v) in [("input", x), ("output", y)] {
                if !v.is_finite() {
                    return Err(Error::invalid(
                        "points",
                        v,
                        format!("the {what} of point {} must be finite", i + 1),
                    ));
                }
            }
            if i > 0 && x <= t.x[i - 1] {
                return Err(Error::invalid(
                    "points",
                    x,
                    format!(
                        "inputs must be strictly increasing: point {} (input {x}) is not above point {} (input {})",
                        i + 1,
                        i,
                        t.x[i - 1]
                    ),
                ));
            }
            t.x[i] = x;
            t.y[i] = y;
        }
        Ok(t)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Always false: a table has at least two points.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The points `(x_i, y_i)`, in order.
    pub fn points(&self) -> Vec<(f64, f64)> {
        (0..self.len()).map(|i| (self.x[i], self.y[i])).collect()
    }

    /// The table of `y(x + input_offset) + output_offset`: inputs moved by `-input_offset`,
    /// outputs by `+output_offset`.
    ///
    /// # Errors
    ///
    /// As [`Table::new`] (an offset so large that neighbouring inputs round together, or a
    /// non-finite offset).
    pub fn shifted(&self, input_offset: f64, output_offset: f64) -> Result<Self> {
        let pts: Vec<(f64, f64)> = self
            .points()
            .into_iter()
            .map(|(x, y)| (x - input_offset, y + output_offset))
            .collect();
        Table::new(&pts)
    }

    /// Segment `i` (between points `i` and `i + 1`) as `(slope, x_i, y_i)`.
    fn segment(&self, i: usize) -> (f64, f64, f64) {
        let s = (self.y[i + 1] - self.y[i]) / (self.x[i + 1] - self.x[i]);
        (s, self.x[i], self.y[i])
    }
}

impl Serialize for Table {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let v: Vec<[f64; 2]> = self.points().into_iter().map(|(x, y)| [x, y]).collect();
        v.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Table {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v: Vec<[f64; 2]> = Vec::deserialize(d)?;
        let pts: Vec<(f64, f64)> = v.into_iter().map(|[x, y]| (x, y)).collect();
        Table::new(&pts).map_err(serde::de::Error::custom)
    }
}

/// The coefficients `c_0, c_1, ..., c_n` of a polynomial element (`n <=`
/// [`MAX_POLYNOMIAL_DEGREE`]), built only by [`Coefficients::new`]. Serialized as a list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    len: u8,
    c: [f64; MAX_POLYNOMIAL_DEGREE + 1],
}

impl Coefficients {
    /// The polynomial `sum_k c[k] x^k`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `coefficients`: none, more than
    /// `MAX_POLYNOMIAL_DEGREE + 1`, or a non-finite one.
    pub fn new(c: &[f64]) -> Result<Self> {
        if c.is_empty() || c.len() > MAX_POLYNOMIAL_DEGREE + 1 {
            return Err(Error::invalid(
                "coefficients",
                c.len() as f64,
                format!(
                    "a polynomial needs 1 to {} coefficients (degree at most {MAX_POLYNOMIAL_DEGREE})",
                    MAX_POLYNOMIAL_DEGREE + 1
                ),
            ));
        }
        let mut out = Coefficients {
            len: c.len() as u8,
            c: [0.0; MAX_POLYNOMIAL_DEGREE + 1],
        };
        for (k, &v) in c.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(
                    "coefficients",
                    v,
                    format!("the coefficient of x^{k} must be finite"),
                ));
            }
            out.c[k] = v;
        }
        Ok(out)
    }

    /// The coefficients, lowest power first.
    pub fn as_slice(&self) -> &[f64] {
        &self.c[..self.len as usize]
    }

    /// `p(x)` by Horner's rule.
    pub fn value(&self, x: f64) -> f64 {
        self.as_slice().iter().rev().fold(0.0, |acc, c| acc * x + c)
    }

    /// `p'(x)` by Horner's rule.
    pub fn derivative(&self, x: f64) -> f64 {
        self.as_slice()
            .iter()
            .enumerate()
            .skip(1)
            .rev()
            .fold(0.0, |acc, (k, c)| acc * x + k as f64 * c)
    }
}

impl Serialize for Coefficients {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.as_slice().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Coefficients {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v: Vec<f64> = Vec::deserialize(d)?;
        Coefficients::new(&v).map_err(serde::de::Error::custom)
    }
}

/// The dual-input describing function at one `(bias, amplitude)`: the output's mean and the gain
/// of its fundamental (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DualInput {
    /// Mean output `F0(B, A)`.
    pub mean: f64,
    /// `N_A(B, A)`, the fundamental's amplitude over `A`; its phase part (the cosine
    /// coefficient over `A`, zero for memoryless elements) is `gain_im`.
    pub gain: f64,
    /// The cosine coefficient of the fundamental over `A` (negative for a lagging fundamental).
    pub gain_im: f64,
}

/// A memoryless piecewise-linear curve: breakpoints `x[0] < x[1] < ...` and, on piece `i`
/// (between `x[i-1]` and `x[i]`), `y = y_ref[i] + slope[i] (x - x_ref[i])`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pieces {
    pub(crate) n: usize,
    pub(crate) x: [f64; MAX_BREAKS],
    pub(crate) piece: [(f64, f64, f64); MAX_BREAKS + 1],
}

impl Pieces {
    /// Builds from breakpoints and the `n + 1` pieces `(slope, x_ref, y_ref)`.
    pub(crate) fn new(x: &[f64], pieces: &[(f64, f64, f64)]) -> Self {
        debug_assert_eq!(x.len() + 1, pieces.len());
        let mut p = Pieces {
            n: x.len(),
            x: [0.0; MAX_BREAKS],
            piece: [(0.0, 0.0, 0.0); MAX_BREAKS + 1],
        };
        p.x[..x.len()].copy_from_slice(x);
        p.piece[..pieces.len()].copy_from_slice(pieces);
        p
    }

    /// The output of piece `i` at `x`.
    pub(crate) fn eval(&self, i: usize, x: f64) -> f64 {
        let (s, xr, yr) = self.piece[i];
        yr + s * (x - xr)
    }

    /// The piece holding `x` (a breakpoint belongs to the piece above it).
    pub(crate) fn index(&self, x: f64) -> usize {
        self.x[..self.n].iter().take_while(|&&b| x >= b).count()
    }

    /// The output at `x`.
    pub(crate) fn value(&self, x: f64) -> f64 {
        self.eval(self.index(x), x)
    }

    /// The dual-input describing function in closed form (module docs).
    pub(crate) fn dual(&self, bias: f64, amplitude: f64) -> DualInput {
        let a = amplitude;
        let (s0, _, _) = self.piece[0];
        let mut mean = self.eval(0, bias);
        let mut gain = s0;
        for i in 0..self.n {
            let xi = self.x[i];
            let ds = self.piece[i + 1].0 - self.piece[i].0;
            let jump = self.eval(i + 1, xi) - self.eval(i, xi);
            let u = (xi - bias) / a;
            if u <= -1.0 {
                // Always above the breakpoint: the whole ramp and step act.
                mean += ds * (bias - xi) + jump;
                gain += ds;
            } else if u < 1.0 {
                let r = (1.0 - u * u).sqrt();
                let asn = u.asin();
                mean += ds * a * (r - u * (0.5 * PI - asn)) / PI + jump * (0.5 - asn / PI);
                gain += ds * (0.5 - (asn + u * r) / PI) + jump * 2.0 * r / (PI * a);
            }
        }
        DualInput {
            mean,
            gain,
            gain_im: 0.0,
        }
    }
}

/// The curve of a three-level relay with offsets as pieces.
pub(crate) fn three_level_pieces(level: f64, half_width: f64, c_in: f64, c_out: f64) -> Pieces {
    let (lo, hi) = (-half_width - c_in, half_width - c_in);
    Pieces::new(
        &[lo, hi],
        &[
            (0.0, lo, c_out - level),
            (0.0, lo, c_out),
            (0.0, hi, c_out + level),
        ],
    )
}

/// The curve of an asymmetric saturation with offsets as pieces.
pub(crate) fn asymmetric_pieces(
    slope: f64,
    lower: f64,
    upper: f64,
    c_in: f64,
    c_out: f64,
) -> Pieces {
    let (lo, hi) = (lower / slope - c_in, upper / slope - c_in);
    Pieces::new(
        &[lo, hi],
        &[
            (0.0, lo, lower + c_out),
            (slope, -c_in, c_out),
            (0.0, hi, upper + c_out),
        ],
    )
}

/// The curve of a table as pieces: breakpoints at its interior points.
pub(crate) fn table_pieces(t: &Table) -> Pieces {
    let n = t.len();
    let x: Vec<f64> = t.x[1..n - 1].to_vec();
    let pieces: Vec<(f64, f64, f64)> = (0..n - 1).map(|i| t.segment(i)).collect();
    Pieces::new(&x, &pieces)
}

/// `E[sin^j theta]` over a period: `binom(j, j/2)/2^j` for even `j`, else 0.
fn sine_moment(j: usize) -> f64 {
    if j % 2 == 1 {
        return 0.0;
    }
    binomial(j, j / 2) / 2f64.powi(j as i32)
}

/// `binom(n, k)` as a float (exact for the degrees used here).
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The dual-input describing function of `sum_k c_k (x + c_in)^k + c_out` in closed form.
pub(crate) fn polynomial_dual(
    c: &Coefficients,
    c_in: f64,
    c_out: f64,
    bias: f64,
    amplitude: f64,
) -> DualInput {
    let b = bias + c_in;
    let a = amplitude;
    let (mut mean, mut gain) = (c_out, 0.0);
    for (k, &ck) in c.as_slice().iter().enumerate() {
        for j in 0..=k {
            let t = ck * binomial(k, j) * b.powi((k - j) as i32) * a.powi(j as i32);
            mean += t * sine_moment(j);
            // b1/A = (2/A) E[y sin]: the term x^j sin = A^j sin^(j+1).
            gain += 2.0 * t * sine_moment(j + 1) / a;
        }
    }
    DualInput {
        mean,
        gain,
        gain_im: 0.0,
    }
}
