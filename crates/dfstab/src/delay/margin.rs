//! Crossings in the delay at a fixed gain: the gain crossovers `|A(jw)| = |B(jw)|` (a polynomial
//! in `w^2`), the delays that put a root on the axis at each, and the delay margin (module docs of
//! [`super`], section 4).

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::cpoly::norm_sqr_on_axis;
use super::{DelayLoop, Direction};
use crate::error::{require_finite, Result};

/// A gain crossover of the open loop `(B/A) e^{-s tau}` with what the delay does there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crossover {
    /// Crossover frequency `w_c`, rad/s (`|B(j w_c)| = |A(j w_c)|`).
    pub w: f64,
    /// Phase margin at the loop's delay, degrees: `180 + arg(B/A e^{-j w_c tau})` wrapped to
    /// `(-180, 180]`.
    pub phase_margin_deg: f64,
    /// The extra delay that puts a root at `j w_c` first, s: `(PM mod 360 deg)/w_c` in radians.
    pub extra_delay: f64,
    /// The further delays that do it again, `extra_delay + m period`, `m = 1, 2, ...`: the
    /// period `2 pi/w_c`, s.
    pub period: f64,
    /// Which way the roots at `+- j w_c` go as the delay grows through `tau + extra_delay` (the
    /// same for every `m`).
    pub direction: Direction,
}

/// The delay margin of the loop at one gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum DelayMargin {
    /// The loop is stable, and this extra delay (s) first puts a root on the imaginary axis, at
    /// the frequency `w` (rad/s); any longer delay up to the next crossing is unstable.
    Extra {
        /// The extra delay, s.
        delay: f64,
        /// The crossover frequency where the root crosses, rad/s.
        w: f64,
    },
    /// The loop is stable and `|B/A| != 1` at every frequency: no delay can destabilise it.
    Unlimited,
    /// The loop is already unstable at its delay; no margin.
    Unstable {
        /// Roots in the right half-plane.
        rhp_roots: usize,
    },
}

/// The delay margin with every gain crossover ([`DelayLoop::delay_margin`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayMargins {
    /// The gain.
    pub k: f64,
    /// The loop's delay, s.
    pub tau: f64,
    /// Right-half-plane roots at that delay.
    pub rhp_roots: usize,
    /// Every gain crossover, ascending in frequency.
    pub crossovers: Vec<Crossover>,
    /// The margin.
    pub margin: DelayMargin,
}

impl DelayLoop {
    /// Every gain crossover of the open loop `(B/A) e^{-s tau}` at gain `k` (module docs,
    /// section 4): the positive roots of `|A|^2 - |B|^2` in `w^2` (companion-matrix roots, each
    /// polished by Newton steps on `|A(jw)|^2 - |B(jw)|^2` evaluated directly), ascending.
    ///
    /// # Errors
    ///
    /// A non-finite `k` (`gain`).
    pub fn gain_crossovers(&self, k: f64) -> Result<Vec<Crossover>> {
        require_finite("gain", k)?;
        let b = self.b_at(k);
        let h = &norm_sqr_on_axis(&self.a) - &norm_sqr_on_axis(&b);
        let (da, db) = (self.a.derivative(), b.derivative());
        // h(w) = |A(jw)|^2 - |B(jw)|^2 and dh/dw = 2 Re(conj(A) j A') - 2 Re(conj(B) j B').
        let hw = |w: f64| {
            let s = Complex64::new(0.0, w);
            let (av, bv) = (self.a.eval_c(s), b.eval_c(s));
            let j = Complex64::new(0.0, 1.0);
            let d =
                2.0 * (av.conj() * j * da.eval_c(s)).re - 2.0 * (bv.conj() * j * db.eval_c(s)).re;
            (av.norm_sqr() - bv.norm_sqr(), d)
        };
        let mut out = Vec::new();
        for x in h.real_roots_in(0.0, f64::INFINITY) {
            let mut w = x.sqrt();
            if w <= 0.0 {
                continue;
            }
            for _ in 0..4 {
                let (v, d) = hw(w);
                if d == 0.0 {
                    break;
                }
                let next = w - v / d;
                if next > 0.0 && hw(next).0.abs() < v.abs() {
                    w = next;
                } else {
                    break;
                }
            }
            out.push(self.crossover(&b, w));
        }
        out.sort_by(|x, y| x.w.total_cmp(&y.w));
        out.dedup_by(|x, y| (x.w - y.w).abs() <= 1e-12 * y.w);
        Ok(out)
    }

    fn crossover(&self, b: &crate::poly::Poly, w: f64) -> Crossover {
        let s = Complex64::new(0.0, w);
        let ratio = b.eval_c(s) / self.a.eval_c(s);
        let pm = wrap(PI + ratio.arg() - w * self.tau);
        let extra = pm.rem_euclid(TAU) / w;
        // Direction: ds/dtau = s B e^{-s tau_c} / (dP/ds) at the delay tau_c = tau + extra.
        let tau_c = self.tau + extra;
        let e = (-s * tau_c).exp();
        let bv = b.eval_c(s);
        let dp = self.a.derivative().eval_c(s) + (b.derivative().eval_c(s) - bv * tau_c) * e;
        let direction = Direction::from_rate(s * bv * e / dp);
        Crossover {
            w,
            phase_margin_deg: pm.to_degrees(),
            extra_delay: extra,
            period: TAU / w,
            direction,
        }
    }

    /// The delay margin at gain `k`: the right-half-plane count at the loop's delay
    /// ([`DelayLoop::rhp_roots`]) and, for a stable loop, the smallest extra delay over every
    /// gain crossover ([`DelayLoop::gain_crossovers`]).
    ///
    /// ```
    /// use dfstab::delay::{DelayLoop, DelayMargin};
    /// use dfstab::poly::Poly;
    /// // k/s closed through a delay: tau* = pi/(2 k).
    /// let q = DelayLoop::new(Poly::new(vec![0.0, 1.0]), Poly::default(), Poly::constant(1.0), 0.0).unwrap();
    /// let m = q.delay_margin(2.0).unwrap();
    /// let DelayMargin::Extra { delay, w } = m.margin else { panic!() };
    /// assert!((delay - std::f64::consts::PI / 4.0).abs() < 1e-14 && (w - 2.0).abs() < 1e-14);
    /// ```
    ///
    /// # Errors
    ///
    /// Those of [`DelayLoop::rhp_roots`] (a root already on the axis among them).
    pub fn delay_margin(&self, k: f64) -> Result<DelayMargins> {
        let rhp_roots = self.rhp_roots(k)?;
        let crossovers = self.gain_crossovers(k)?;
        let margin = if rhp_roots > 0 {
            DelayMargin::Unstable { rhp_roots }
        } else {
            crossovers
                .iter()
                .min_by(|x, y| x.extra_delay.total_cmp(&y.extra_delay))
                .map_or(DelayMargin::Unlimited, |c| DelayMargin::Extra {
                    delay: c.extra_delay,
                    w: c.w,
                })
        };
        Ok(DelayMargins {
            k,
            tau: self.tau,
            rhp_roots,
            crossovers,
            margin,
        })
    }
}

/// An angle wrapped to `(-pi, pi]`.
fn wrap(x: f64) -> f64 {
    let y = x.rem_euclid(TAU);
    if y > PI {
        y - TAU
    } else {
        y
    }
}
