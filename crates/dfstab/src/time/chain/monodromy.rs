//! The pieces of the exact monodromy ([`crate::time::monodromy`]) that belong to a chain of
//! more than one stage (issue 24 item 3): the chain's vector field in a combination of modes,
//! its Jacobian, the gradient of `e'`, and the surface normal and reset Jacobian of every
//! stage's event. [`crate::time::monodromy::return_jacobian`] takes them in place of the single
//! element's and runs the one variational integration (matrix exponentials on the affine
//! modes, the sixth-order Magnus step where an engine with `u = sin(beta)` is free, a saltation
//! matrix at each event, the event-map derivative at the section).
//!
//! # Derivatives stage by stage
//!
//! Within a combination of modes every stage is affine in its input and its state (all but the
//! engine's `sin(beta)`), so the gradients with respect to the full state follow stage by stage
//! as the values do in [`ChainModel::values`] and [`ChainModel::rates`]: `grad v_0 = -C`,
//! `grad v_{i+1}` from `grad v_i` and the stage's own state (a saturation `k grad v_i` inside,
//! 0 outside; a slewing rate limiter the unit vector of its state; a linear block
//! `d grad v_i + sum_q c_q grad z_q`; the engine `cos(beta) grad beta`), then
//! `grad e' = -C A + (-C B) grad u`, and the rates `grad v_i'` in the same order (the engine's
//! `d/dy [cos(beta) beta'] = -sin(beta) beta' grad beta + cos(beta) grad beta'`). The
//! Jacobian's rows are those of `A x + B u` and of [`ChainModel::state_rhs`] differentiated the
//! same way. A test checks them against central differences of the field.
//!
//! # Events
//!
//! The event of a piece boundary is the first stage whose mode changed (the driver enters one
//! stage's mode and only settles the stages after it), or an engine whose state jumped with its
//! mode unchanged (a touch). Its function is that stage's transition out of the old modes
//! ([`ChainModel::transitions`]), with the gradient:
//!
//! | event function | `n` |
//! |----------------|-----|
//! | `v_j - level` | `grad v_j` |
//! | `v_j' - level` | `grad v_j'` |
//! | `k (v_j - b) - s` | `k grad v_j - e_s` |
//! | `v_j - s` (rate limiter catching up) | `grad v_j - e_s` |
//! | `beta - level` | `e_beta` |
//!
//! and the reset of [`ChainModel::enter`]: a backlash or rate limiter sets its state to its
//! output before the event (`R_y`'s row of the state is `grad v_{j+1}` in the old modes), a
//! relay with hysteresis sets its level (a zero row), an impact or touch of the engine zeroes
//! the rows of `beta` and `beta'`; a release (and an impact from rest) has `S = I`, both fields
//! agreeing there. A relay's jump that resets a later stage's state has that stage's rows too,
//! in signal order over the reset so far (`y+ = R(y-)`, chain rule): a later relay with
//! hysteresis switched by the jump sets its level (a zero row); a backlash clamped by the jump
//! sets its state to its edge `k (v_i -+ b)` at its new input, the row `k grad v_i` (in the new
//! modes, at the state after the event) composed with the rows before it. A test checks the
//! monodromy of a relay with hysteresis, a proper block and a backlash (the jump clamps the
//! backlash at every switch) against central differences of the return map. Any other later
//! stage moved by an event is refused by name (an engine's states do not jump with its input).

// Exact comparisons are intended: the driver puts states exactly on surfaces and stops.
#![allow(clippy::float_cmp)]

use super::code::*;
use super::stages::ChainEv;
use super::{ChainModel, ChainModes, Kind};
use crate::error::{Error, Result};
use crate::time::element::Model;

/// Rows of a square matrix over the full state (capacity `N`).
pub(crate) type Rows<const N: usize> = [[f64; N]; N];

/// The gradients of every stage's input and of its rate in one combination of modes.
struct Grads<const N: usize> {
    gv: Vec<[f64; N]>,
    gvd: Vec<[f64; N]>,
}

fn unit<const N: usize>(i: usize) -> [f64; N] {
    let mut u = [0.0; N];
    u[i] = 1.0;
    u
}

fn scale<const N: usize>(g: &[f64; N], k: f64) -> [f64; N] {
    g.map(|x| k * x)
}

/// `a + k b`.
fn axpy<const N: usize>(a: &mut [f64; N], k: f64, b: &[f64; N]) {
    for (x, y) in a.iter_mut().zip(b) {
        *x += k * y;
    }
}

impl ChainModel {
    /// The gradients of the stage inputs and of their rates (see the module docs).
    fn grads<const N: usize>(&self, model: &Model<N>, m: &ChainModes, y: &[f64; N]) -> Grads<N> {
        let len = self.stages.len();
        let mut gv = vec![[0.0; N]; len + 1];
        for (j, c) in model.c.iter().enumerate() {
            gv[0][j] = -c;
        }
        for (i, k) in self.stages.iter().enumerate() {
            gv[i + 1] = Self::stage_gradient(k, m.0[i], &gv[i], y);
        }
        let mut gvd = vec![[0.0; N]; len + 1];
        for (j, ca) in model.ca.iter().enumerate() {
            gvd[0][j] = *ca;
        }
        let gu = gv[len];
        axpy(&mut gvd[0], model.cb, &gu);
        for (i, k) in self.stages.iter().enumerate() {
            let mi = m.0[i];
            let g = gvd[i];
            gvd[i + 1] = match *k {
                Kind::Saturation { k, .. } => scale(&g, if mi == INNER { k } else { 0.0 }),
                Kind::DeadZone { k, .. } => scale(&g, if mi == INNER { 0.0 } else { k }),
                Kind::Relay { .. } | Kind::Hysteresis { .. } => [0.0; N],
                Kind::Backlash { k, .. } => scale(&g, if mi == FREE { 0.0 } else { k }),
                Kind::Rate { .. } => {
                    if mi == TRACKING {
                        g
                    } else {
                        [0.0; N]
                    }
                }
                Kind::Engine { sine, slot, .. } => {
                    let mut h = [0.0; N];
                    if mi == ENGINE_FREE {
                        if sine {
                            h[slot] = -y[slot].sin() * y[slot + 1];
                            h[slot + 1] = y[slot].cos();
                        } else {
                            h[slot + 1] = 1.0;
                        }
                    }
                    h
                }
                Kind::Linear {
                    ord,
                    ref a,
                    ref b,
                    ref c,
                    d,
                    slot,
                } => {
                    let mut h = scale(&g, d);
                    for p in 0..ord {
                        axpy(&mut h, c[p] * b[p], &gv[i]);
                        for q in 0..ord {
                            h[slot + q] += c[p] * a[p * ord + q];
                        }
                    }
                    h
                }
            };
        }
        Grads { gv, gvd }
    }

    /// The chain loop's vector field in modes `m` at `y` (the driver's right-hand side).
    pub(crate) fn flow<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        y: &[f64; N],
    ) -> [f64; N] {
        let mut dy = [0.0; N];
        let v = self.values(m, y, model.e(y));
        let ed = model.linear_rhs(y, v[self.stages.len()], &mut dy);
        let vd = self.rates(m, y, &v, ed);
        self.state_rhs(m, y, &v, &vd, &mut dy);
        dy
    }

    /// Whether the field of modes `m` is affine (constant Jacobian): all but a free engine with
    /// `u = sin(beta)`.
    pub(crate) fn affine(&self, m: &ChainModes) -> bool {
        !self
            .stages
            .iter()
            .enumerate()
            .any(|(i, k)| matches!(k, Kind::Engine { sine: true, .. }) && m.0[i] == ENGINE_FREE)
    }

    /// The gradient of `e'` in modes `m` at `y`, over the full state.
    pub(crate) fn grad_edot<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        y: &[f64; N],
    ) -> [f64; N] {
        self.grads(model, m, y).gvd[0]
    }

    /// The Jacobian of [`ChainModel::flow`] in modes `m` at `y`, as rows over the full state.
    pub(crate) fn jacobian<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        y: &[f64; N],
    ) -> Rows<N> {
        let g = self.grads(model, m, y);
        let n = model.n;
        let gu = g.gv[self.stages.len()];
        let mut j = [[0.0; N]; N];
        for (r, row) in j.iter_mut().enumerate().take(n) {
            row[..n].copy_from_slice(&model.a[r * n..(r + 1) * n]);
            axpy(row, model.b[r], &gu);
        }
        for (i, k) in self.stages.iter().enumerate() {
            let mi = m.0[i];
            match *k {
                Kind::Saturation { .. }
                | Kind::DeadZone { .. }
                | Kind::Relay { .. }
                | Kind::Hysteresis { .. } => {}
                Kind::Backlash { k, slot, .. } => {
                    if mi != FREE {
                        j[slot] = scale(&g.gvd[i], k);
                    }
                }
                Kind::Rate { slot, .. } => {
                    if mi == TRACKING {
                        j[slot] = g.gvd[i];
                    }
                }
                Kind::Engine { wn, xi, slot, .. } => {
                    if mi == ENGINE_FREE {
                        j[slot] = unit(slot + 1);
                        let mut r = scale(&g.gv[i], wn * wn);
                        r[slot] -= wn * wn;
                        r[slot + 1] -= 2.0 * xi * wn;
                        j[slot + 1] = r;
                    }
                }
                Kind::Linear {
                    ord,
                    ref a,
                    ref b,
                    slot,
                    ..
                } => {
                    for p in 0..ord {
                        let mut r = scale(&g.gv[i], b[p]);
                        for q in 0..ord {
                            r[slot + q] += a[p * ord + q];
                        }
                        j[slot + p] = r;
                    }
                }
            }
        }
        j
    }

    /// The start of the fundamental matrix at a section point in modes `m`, when a stage's
    /// state is slaved to its input there (a rate limiter tracking, `s = v_j`; a backlash
    /// engaged, `s = k (v_j -+ b)`): a perturbation off that constraint is undone at once by a
    /// slew or a release and re-engagement that lasts a time of its size, so to first order it
    /// is projected back onto it, `delta s = k grad v_j . delta y` (stage by stage, as a later
    /// stage's input holds an earlier one's state). Without this the tracking mode's variational
    /// equation keeps the perturbation (`d/dt (delta s - delta v_j) = 0`) and the return map
    /// would show a spurious multiplier 1. `None` when no stage is slaved.
    pub(crate) fn start_projection<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        y: &[f64; N],
    ) -> Option<Rows<N>> {
        let g = self.grads(model, m, y);
        let mut p: Rows<N> = std::array::from_fn(unit);
        let mut any = false;
        for (j, k) in self.stages.iter().enumerate() {
            let (slot, gain) = match (k, m.0[j]) {
                (Kind::Rate { slot, .. }, TRACKING) => (*slot, 1.0),
                (Kind::Backlash { slot, k, .. }, ENGAGED_UP | ENGAGED_DOWN) => (*slot, *k),
                _ => continue,
            };
            // Row `slot` of P: gain * grad v_j^T P (the rows of earlier slots already set).
            let mut row = [0.0; N];
            for (q, gq) in g.gv[j].iter().enumerate() {
                if *gq != 0.0 {
                    axpy(&mut row, gain * gq, &p[q]);
                }
            }
            p[slot] = row;
            any = true;
        }
        any.then_some(p)
    }

    /// The slots of stage `i`'s states.
    fn slots(&self, i: usize) -> std::ops::Range<usize> {
        match self.stages[i] {
            Kind::Hysteresis { slot, .. }
            | Kind::Backlash { slot, .. }
            | Kind::Rate { slot, .. } => slot..slot + 1,
            Kind::Engine { slot, .. } => slot..slot + 2,
            Kind::Linear { ord, slot, .. } => slot..slot + ord,
            _ => 0..0,
        }
    }

    /// The surface normal and the reset Jacobian (rows over the full state) of the event between
    /// the pieces in modes `from` (ending at `ym`) and `to` (starting at `yp`), or `None` when
    /// the saltation matrix is `I` (see the module docs).
    ///
    /// # Errors
    ///
    /// [`Error::Numerical`] for a relay's jump that resets a later stage's state.
    pub(crate) fn event<const N: usize>(
        &self,
        model: &Model<N>,
        from: &ChainModes,
        to: &ChainModes,
        ym: &[f64; N],
        yp: &[f64; N],
        t: f64,
    ) -> Result<Option<([f64; N], Rows<N>)>> {
        let len = self.stages.len();
        let moved = |i: usize| {
            self.slots(i)
                .any(|s| (ym[s] - yp[s]).abs() > 1e-12 * (1.0 + ym[s].abs()))
        };
        let trigger = (0..len).find(|&i| from.0[i] != to.0[i]).or_else(|| {
            (0..len).find(|&i| matches!(self.stages[i], Kind::Engine { .. }) && moved(i))
        });
        let Some(j) = trigger else {
            return Ok(None);
        };
        // The later stages the event reset (a relay's jump clamping a backlash, or switching
        // a later relay with hysteresis): their reset rows follow `r`'s below.
        let later: Vec<usize> = (j + 1..len).filter(|&i| moved(i)).collect();
        if let Some(&i) = later.iter().find(|&&i| {
            !matches!(
                self.stages[i],
                Kind::Backlash { .. } | Kind::Hysteresis { .. }
            )
        }) {
            return Err(Error::Numerical {
                what: "exact monodromy",
                detail: format!(
                    "at t = {t} the event of stage {j} of the chain reset the state of stage {i}: \
                     its saltation matrix is not taken (only a backlash's or a relay's with \
                     hysteresis)"
                ),
            });
        }
        let g = self.grads(model, from, ym);
        let tr: Vec<_> = self
            .transitions(from)
            .into_iter()
            .filter(|x| x.0 == j)
            .collect();
        let slot = self.slots(j).start;
        let ev = match (tr.as_slice(), &self.stages[j]) {
            ([one], _) => one.1,
            (_, &Kind::Engine { bl, .. }) => ChainEv::Beta(if ym[slot] > 0.0 { bl } else { -bl }),
            (many, _) => match many.iter().find(|x| x.3 == to.0[j]) {
                Some(x) => x.1,
                None => return Ok(None),
            },
        };
        let nv = match ev {
            ChainEv::V(_) => g.gv[j],
            ChainEv::VDot(_) => g.gvd[j],
            ChainEv::Edge(k, _) => {
                let mut x = scale(&g.gv[j], k);
                x[slot] -= 1.0;
                x
            }
            ChainEv::CatchUp => {
                let mut x = g.gv[j];
                x[slot] -= 1.0;
                x
            }
            ChainEv::Beta(_) => unit(slot),
        };
        let mut r: Rows<N> = std::array::from_fn(unit);
        match self.stages[j] {
            Kind::Hysteresis { slot, .. } => r[slot] = [0.0; N],
            Kind::Backlash { slot, .. } | Kind::Rate { slot, .. } => r[slot] = g.gv[j + 1],
            Kind::Engine { slot, .. } => {
                let arrival = from.0[j] == ENGINE_FREE;
                if !arrival || ym[slot + 1] == 0.0 {
                    // A release, or a dwell from rest: both fields agree there.
                    return Ok(None);
                }
                r[slot] = [0.0; N];
                r[slot + 1] = [0.0; N];
            }
            _ => {}
        }
        if !later.is_empty() {
            // A later stage reset by the jump: a relay with hysteresis sets its level (a zero
            // row); a backlash clamped sets its state to its edge `k (v_i -+ b)` at its new
            // input, whose gradient over the state after the event (the new modes, at `yp`) is
            // `k grad v_i`, composed with the rows of the reset before it (chain rule over
            // `y+ = R(y-)`, stage by stage in signal order).
            let to_g = self.grads(model, to, yp);
            for i in later {
                match self.stages[i] {
                    Kind::Hysteresis { slot, .. } => r[slot] = [0.0; N],
                    Kind::Backlash { k, slot, .. } => {
                        let mut row = [0.0; N];
                        for (s, c) in to_g.gv[i].iter().enumerate() {
                            if *c != 0.0 {
                                axpy(&mut row, k * c, &r[s]);
                            }
                        }
                        r[slot] = row;
                    }
                    _ => {}
                }
            }
        }
        Ok(Some((nv, r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::StateSpace;
    use crate::nonlinearity::chain::LinearBlock;
    use crate::nonlinearity::chain::MAX_STAGES;
    use crate::nonlinearity::{Chain, Element, Stage};
    use crate::poly::Poly;
    use crate::statics::StaticNonlinearity;
    use crate::tf::Tf;
    use crate::time::TimeLoop;

    /// The analytic Jacobian of every mode combination a rate limit, a saturation and a linear
    /// block go through against central differences of the field (affine: to rounding).
    #[test]
    fn jacobian_matches_central_differences() {
        let tf = Tf::new(Poly::new(vec![2.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
        let ss = StateSpace::from_tf(&tf).unwrap();
        let chain = Chain::new(vec![
            Stage::Element(Element::RateLimit { rate: 0.5 }),
            Stage::Linear(
                LinearBlock::new(Poly::new(vec![1.0]), Poly::new(vec![1.0, 1.0])).unwrap(),
            ),
            Stage::Element(Element::Static {
                element: StaticNonlinearity::Saturation {
                    slope: 1.0,
                    breakpoint: 1.0,
                },
            }),
        ])
        .unwrap();
        let tl = TimeLoop::with_chain(ss, chain).unwrap();
        let model = Model::<8>::new(&tl);
        let Some(Ok(c)) = &model.chain else {
            panic!("no chain model")
        };
        // x0, x1, the rate limiter's state (slot 2), the block's (slot 3).
        let y = [0.3, -0.7, 0.4, 0.2, 0.0, 0.0, 0.0, 0.0];
        for (m0, m2) in [(TRACKING, INNER), (SLEW_UP, UPPER), (SLEW_DOWN, LOWER)] {
            let mut modes = ChainModes([0; MAX_STAGES], 3);
            modes.0[0] = m0;
            modes.0[2] = m2;
            let j = c.jacobian(&model, &modes, &y);
            for col in 0..8 {
                let h = 1e-6;
                let (mut a, mut b) = (y, y);
                a[col] += h;
                b[col] -= h;
                let (fa, fb) = (c.flow(&model, &modes, &a), c.flow(&model, &modes, &b));
                for row in 0..8 {
                    let fd = (fa[row] - fb[row]) / (2.0 * h);
                    assert!(
                        (fd - j[row][col]).abs() < 1e-8,
                        "modes {m0} {m2}: J[{row}][{col}] = {} against {fd}",
                        j[row][col]
                    );
                }
            }
        }
    }
}
