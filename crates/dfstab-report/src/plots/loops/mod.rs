//! The figures of a loop's report (`dfstab report --loop FILE`, `Loop.report` in Python), drawn
//! from a [`LoopReport`] (computed by [`dfstab::loop_report::compute`]; nothing is computed here).
//! Each drawing function takes the library result it draws ([`linear`]: a root locus, gain-phase
//! curves; [`cycles`](mod@cycles): describing-function lines, harmonic balance cases and boundary
//! branches, a run with its exact orbit); [`registry`] adapts the report to them, in page order, as
//! [`super::paper::registry`] does for the paper.

pub mod cycles;
pub mod linear;
pub mod rate_limit;

use dfstab::loop_report::LoopReport;

use super::Figure;
use cycles::{cycles, cycles_data, df, df_data, sim, sim_data};
use linear::{bode, bode_data, gain_phase, gain_phase_data, root_locus, root_locus_data};
use rate_limit::{rate, rate_data};

/// The figures of the loop report, in page order; a figure whose data are absent (no
/// linearisation, no cycle with an exact orbit) is left out.
pub fn registry() -> Vec<Figure<LoopReport>> {
    vec![
        figure!(
            "looprl",
            "Linear stability in the gain: root locus",
            "Closed-loop roots of the loop closed through the element's small-signal \
                      linearisation (feedback::Loop::linearisation) as the gain grows from 0 \
                      (squares) to the report's largest gain (dots), with the exact stable \
                      intervals and imaginary-axis crossings of the gain in the title and the \
                      legend (Loop::stable_gains: the crossing method of linear on P0 + k P1). \
                      Not drawn for a relay (no small-signal gain).",
            |r| root_locus_data(r.root_locus.as_ref()?),
            |r, a| {
                root_locus(
                    r.root_locus.as_ref(),
                    r.linear.as_ref(),
                    &r.summary.gain_name,
                    a,
                )
            }
        ),
        figure!(
            "loopgp",
            "Gain-phase plot of L(jω) with the −1/N loci",
            "|L(jω)| (log axis) against its phase (continuous in ω) at the loop's gain \
                      (black) and at half and twice it (grey), with the loci of −1/N of the \
                      element (nonlinearity::Nonlinearity, every branch; one locus per frequency for \
                      a frequency-dependent element, coloured) over the report's amplitude grid. \
                      A limit cycle is where L(jω) = −1/N at the same ω and amplitude (eq. 27): \
                      the red marks are the exact roots of harmonic balance at the loop's gain \
                      (balance::limit_cycles; filled stable, open unstable).",
            |r| gain_phase_data(&r.gain_phase, &r.describing, &r.cycle_points),
            |r, a| {
                gain_phase(
                    &r.gain_phase,
                    &r.describing,
                    &r.cycle_points,
                    r.summary.gain,
                    &r.summary.gain_name,
                    a,
                )
            }
        ),
        figure!(
            "loopbode",
            "Bode plot of L(jω)",
            "Gain in dB (top) and phase (bottom) of the linear part L(jω) against the \
                      frequency, at the loop's gain and at half and twice it; for vehicle loops \
                      the bending and slosh resonances and the filters show here.",
            |r| bode_data(&r.gain_phase),
            |r, a| bode(&r.gain_phase, &r.summary.gain_name, a)
        ),
        figure!(
            "loopdf",
            "Describing function of the element",
            "|N| (top) and phase of N (bottom) against the amplitude of the element's \
                      input (log axis), at each frequency of the report (one for a static \
                      element, whose describing function does not depend on ω); every branch \
                      (steady state) of the element at each amplitude: line through the first \
                      branch, small open circles for the others.",
            |r| df_data(&r.describing),
            |r, a| df(&r.describing, &r.summary.kind, a)
        ),
        figure!(
            "loopcycles",
            "Limit cycles against the gain, with the boundaries",
            "Amplitude of e (top) and frequency (bottom) of every limit cycle of \
                      1 + N L = 0 against the gain. Lines: the boundary branches traced by \
                      pseudo-arclength continuation from the linear crossings and from the cycles \
                      the global search finds (Loop::boundaries; solid stable, dashed unstable by \
                      the sign of the harmonic-balance Jacobian); markers: the global search at \
                      each gain of a uniform sweep (Loop::case_in; filled stable, open unstable); \
                      triangles: the linear crossings; the vertical line: the loop's gain.",
            |r| {
                cycles_data(
                    &r.sweep,
                    r.boundaries
                        .as_ref()
                        .map(|b| (b.branches.as_slice(), b.linear_crossings.as_slice())),
                    scale(r),
                )
            },
            |r, a| {
                cycles(
                    &r.sweep,
                    r.boundaries
                        .as_ref()
                        .map(|b| (b.branches.as_slice(), b.linear_crossings.as_slice())),
                    scale(r),
                    r.summary.gain,
                    &r.summary.gain_name,
                    a,
                )
            }
        ),
        figure!(
            "loopsim",
            "A predicted cycle in the time domain, and its exact orbit",
            "Left: e(t) of the nonlinear loop (time::sim, events at every mode change) \
                      started on the linearised predicted cycle (Loop::cycle_start; for an \
                      unstable prediction, just above the simulated basin threshold), with the \
                      predicted amplitude dashed. Right: the last two periods of the run from a \
                      maximum of e, the exact periodic orbit (time::orbit: Newton on the return \
                      map, with its Floquet multipliers in the legend) over two periods from its \
                      section point, and the describing function's sine A cos ωt.",
            |r| sim_data(r.simulation.as_ref()?),
            |r, a| sim(r.simulation.as_ref(), a)
        ),
        figure!(
            "looprate",
            "The rate limit's effect on the limit cycles",
            "A loop whose nonlinearity has a rate limiter (loop_report::rate_limit): amplitude \
                      of e (top) and frequency (bottom) of the limit cycles against the gain, \
                      by describing function without the rate limit (grey: for the paper's \
                      vehicle, figure 12's curve) and with it (blue: the chain's describing \
                      function from its exact steady state), solid stable, dashed unstable \
                      (Loop::boundaries, Loop::chain_boundaries); red diamonds: the exact \
                      periodic orbits with the rate limit (time::orbit, the attractor reached \
                      from the stable predicted cycle). The page's table gives harmonic \
                      balance's error against them.",
            |r| {
                let s = r.rate_limit.as_ref()?;
                rate_data(s, with_branches(r), scale(r))
            },
            |r, a| match r.rate_limit.as_ref() {
                Some(s) => rate(
                    s,
                    with_branches(r),
                    scale(r),
                    (&r.summary.gain_name, r.summary.vehicle),
                    a,
                ),
                None => Err(crate::plots::DrawError("no rate-limit section".into())),
            }
        ),
    ]
}

/// The boundary branches of the report (with the rate limit, for the rate-limit figure).
fn with_branches(r: &LoopReport) -> &[dfstab::balance::Branch] {
    r.boundaries.as_ref().map_or(&[], |b| b.branches.as_slice())
}

/// The amplitude of `e` per unit of a limit cycle's `sigma`: `beta_l` (rad) for loops whose
/// nonlinearity is or ends in the engine, 1 otherwise.
pub fn scale(r: &LoopReport) -> f64 {
    match r.summary.element.engine() {
        Some(dfstab::nonlinearity::Element::Engine { beta_limit_deg, .. }) => {
            beta_limit_deg.to_radians()
        }
        _ => 1.0,
    }
}
