//! A chain's describing function where its sinusoidal steady state never leaves the linear
//! range of any stage: the chain's own frequency response, decided from closed forms, with no
//! integration (issue 24 item 1's table speed; used by [`super::table`]'s sweep).
//!
//! # The decision
//!
//! The input `v_0 = A sin(w t)` is propagated stage by stage as a sinusoid `a_i sin(w t + phi_i)`
//! with the complex gain `g_i` of the stages before it (`a_i = A |g_i|`). A stage is in its linear
//! range at `(A, w)` when, with the margin [`LINEAR_MARGIN`]:
//!
//! | stage | in its linear range when | its gain there |
//! |-------|--------------------------|----------------|
//! | saturation (`slope k`, breakpoint `d`) | `a_i <= (1 - m) d` | `k` |
//! | dead zone (`slope k`, half-width `d > 0`) | `a_i <= (1 - m) d` | `0` |
//! | rate limiter (`rate R`) | `a_i w <= (1 - m) R` | `1` |
//! | linear block `G` | every pole in the open left half-plane (or a constant `G`) | `G(j w)` |
//!
//! The last stage may also be a saturation or a dead zone past its threshold: its input is then
//! still the sinusoid, and its output's fundamental is its closed-form describing function
//! ([`StaticNonlinearity::describing_function`] at `a_i`, its gain). Every other stage (relays,
//! backlash, the engine, whose steady states coexist, the shaped elements), or a stage past its
//! threshold before the last, is never decided: the node is left to the shooting of
//! [`super::df`]. When it is decided, `N = prod g` (the fundamental of the output over the
//! input's), exactly, and every stage's input amplitude is `a_i`.
//!
//! # Why it is the shooting's steady state
//!
//! The steady state [`super::df`] finds is the one reached from rest. In a chain of these stages
//! it is unique: a stable linear block's response forgets its start exponentially; a static
//! element's output is periodic when its input is; a rate limiter whose input's rate stays below
//! `R - eps` catches its input up within finite time (the gap closes at a rate of at least `eps`)
//! and tracks it from then on. So every stage's input converges to the sinusoid above, which stays
//! inside every stage's linear range, where the chain is the product of its gains (the last
//! stage, memoryless, turns its sinusoidal input into its closed form's fundamental). The margin
//! keeps a node off the kink itself (a rounding of `|G(j w)|` against the integrator's amplitude);
//! just above a threshold the decision is not taken (tests/chain_df_linear.rs checks both, and the
//! values of the decided nodes against the shooting's over the paper's grid).

use num_complex::Complex64;

use super::df::ChainDfPoint;
use crate::nonlinearity::{Chain, Element, Stage};
use crate::statics::StaticNonlinearity;

/// The relative margin `m` below each stage's threshold (module docs).
pub const LINEAR_MARGIN: f64 = 1e-9;

/// The describing function of `chain` at `(amplitude, w)` when its steady state stays in every
/// stage's linear range (module docs), `None` when it does not or a stage is one that is never
/// decided. `periods` is 0 (nothing is integrated). Inputs are those [`super::df`] has checked
/// (`amplitude`, `w` finite and positive); anything else gives `None`.
pub fn linear_range_point(chain: &Chain, amplitude: f64, w: f64) -> Option<ChainDfPoint> {
    if !(amplitude.is_finite() && amplitude > 0.0 && w.is_finite() && w > 0.0) {
        return None;
    }
    let below = |a: f64, threshold: f64| a <= (1.0 - LINEAR_MARGIN) * threshold;
    let mut g = Complex64::new(1.0, 0.0);
    let mut stage_amplitudes = Vec::with_capacity(chain.len() + 1);
    for (i, stage) in chain.stages().iter().enumerate() {
        let a = amplitude * g.norm();
        stage_amplitudes.push(a);
        let gain = match stage {
            Stage::Element(Element::Static {
                element: StaticNonlinearity::Saturation { slope, breakpoint },
            }) if below(a, *breakpoint) => Complex64::new(*slope, 0.0),
            Stage::Element(Element::Static {
                element: StaticNonlinearity::DeadZone { half_width, .. },
            }) if below(a, *half_width) => Complex64::new(0.0, 0.0),
            Stage::Element(Element::RateLimit { rate }) if below(a * w, *rate) => {
                Complex64::new(1.0, 0.0)
            }
            Stage::Linear(b) => {
                let constant = b.tf.den.degree() == Some(0);
                if !(constant || crate::linear::is_hurwitz(&b.tf.den)) {
                    return None;
                }
                b.tf.eval_jw(w)
            }
            // The last stage, a memoryless saturation or dead zone past its threshold: its
            // input is the sinusoid, its output's fundamental the closed form's.
            Stage::Element(Element::Static {
                element:
                    e @ (StaticNonlinearity::Saturation { .. } | StaticNonlinearity::DeadZone { .. }),
            }) if i + 1 == chain.len() => e.describing_function(a).ok()?,
            _ => return None,
        };
        g *= gain;
        if !(g.re.is_finite() && g.im.is_finite()) {
            return None;
        }
    }
    stage_amplitudes.push(amplitude * g.norm());
    Some(ChainDfPoint {
        amplitude,
        w,
        re: g.re,
        im: g.im,
        stage_amplitudes,
        periods: 0,
    })
}
