//! The figures of the paper's report, read from a [`Results`]: [`registry`] lists them in page
//! order, with their titles and captions; the modules draw them by kind ([`engine`]: figures 4-5,
//! [`linear`]: figures 8-9, the Nichols chart and the root locus, [`overlay`]: figure 10,
//! [`regions`]: figure 11, [`boundary`]: figures 12-13, [`df_error`]: the describing function
//! against the exact orbits, [`margins`]: the margins section's figure, [`exact`]: the exact figures of `report --exact`).

pub mod boundary;
pub mod df_error;
pub mod engine;
pub mod exact;
pub mod linear;
pub mod margins;
pub mod overlay;
pub mod regions;

use dfstab::paper::Results;

use super::{part, Figure};

/// Caption of part (a) of figures 12 and 13 (the other parts refer to it).
const BOUNDARY_CAPTION: &str = "Limit cycles of the loop with the engine with stops, traced by \
     pseudo-arclength continuation in (σ, ω, a₁) (balance::boundaries), for ωₙ = 2, 3, 4, 5 rad/s: \
     amplitude ratio σ = β₀/β_l against the rate gain. Solid: stable limit cycle, dashed: unstable \
     (sign of the harmonic-balance Jacobian); dots: frequency ω in rad/s; triangles on σ = 0: the \
     linear stability boundary (linear::crossings), where the curves start. Curves end at the search \
     box (σ ≤ 5), at σ → 0, or at a jump of the describing function. Circles: simulation checkpoints \
     of stable predicted cycles (verify::verify_branches, 300 s runs from the linearised cycle) \
     at (a₁, simulated σ), filled when the simulation confirms the cycle (σ and ω within 10 %), open \
     otherwise; checks that decayed or diverged have no σ and are only in the disagreement table and \
     checkpoints.csv. Crosses: the saddle cycle found exactly (dfstab::time::orbit) at the simulated basin \
     threshold of an unstable predicted cycle, at (a₁, saddle σ): how far the dashed curve is from \
     the true unstable cycle.";

/// Part `j` (attitude gain index) of figure 12 (`k = 0`) or 13 (`k = 1`): the curves of that
/// `(xi, a0)` and their checkpoints; `None` when the boundaries were not computed.
fn boundary_part(r: &Results, k: usize, j: usize) -> Option<boundary::BoundaryPart<'_>> {
    let set = r.boundaries.as_ref()?.get(k)?;
    let a0 = *r.parameters.boundary_a0.get(j)?;
    let curves = set
        .curves
        .iter()
        .filter(|c| (c.a0 - a0).abs() < 1e-12)
        .collect();
    let checkpoints = r
        .checkpoints
        .as_deref()
        .unwrap_or(&[])
        .iter()
        .filter(|c| (c.xi - set.xi).abs() < 1e-12 && (c.a0 - a0).abs() < 1e-12)
        .collect();
    Some(boundary::BoundaryPart {
        xi: set.xi,
        a0,
        a1_max: r.parameters.boundary_a1_max,
        beta_limit_deg: r.parameters.beta_limit_deg,
        curves,
        checkpoints,
    })
}

/// Caption of the exact figures (`report --exact`).
const EXACT_CAPTION: &str = "The exact counterpart of the figure-12/13 part of the same a₀ \
     (report --exact; dfstab::paper::exact): thin lines are the describing-function branches of \
     that figure, thick lines the exact periodic orbits of the nonlinear closed loop continued in \
     a₁ (pseudo-arclength on the Poincaré return map with the exact monodromy, \
     time::continuation), seeded on every describing-function branch at a₁ = 35 s where it \
     passes, else mid-branch; one colour per ωₙ. Solid: stable (every Floquet multiplier inside \
     the unit circle; for the thin lines, the harmonic-balance Jacobian), dashed: unstable. \
     Markers: the bifurcations located on the exact branches (to 1e-10 relative in a₁): filled \
     square fold, triangle flip, cross Neimark–Sacker, open circle grazing (the events per period \
     change), filled circle symmetry breaking, open square other branch point. Triangles on \
     σ = 0: the linear stability boundary. An exact branch ends at the gain range, where the \
     orbit shrinks to the equilibrium, or where the corrector fails (a grazing corner it cannot \
     turn); exact cycles that no describing-function branch comes near are not found.";

/// The exact figure of figure 12 (`k = 0`) or 13 (`k = 1`).
fn exact_fig(r: &Results, k: usize) -> Option<&dfstab::paper::ExactFigure> {
    match k {
        0 => r.exact_fig12.as_ref(),
        _ => r.exact_fig13.as_ref(),
    }
}

/// Part `j` (attitude gain index) of the exact figure 12 (`k = 0`) or 13 (`k = 1`).
fn exact_part(r: &Results, k: usize, j: usize) -> Option<exact::ExactPart<'_>> {
    let df = &r.boundaries.as_ref()?.get(k)?.curves;
    let a0 = *r.parameters.boundary_a0.get(j)?;
    exact::part(exact_fig(r, k)?, df, a0, r.parameters.boundary_a1_max)
}

/// The limit-cycle curves of the case of figure 11 (figure 12's, for its `(xi, wn, a0)`).
fn fig11_curves(r: &Results) -> Option<&dfstab::balance::BoundaryCurves> {
    let f = r.fig11.as_ref()?;
    r.boundaries
        .as_ref()
        .into_iter()
        .flatten()
        .filter(|b| (b.xi - f.xi).abs() < 1e-12)
        .flat_map(|b| b.curves.iter())
        .find(|c| (c.wn - f.wn).abs() < 1e-12 && (c.a0 - f.map.a0).abs() < 1e-12)
}

/// Every figure of the report, in page order. Add a figure here (and its two functions in a
/// module of this one) and the report, the files and the tests pick it up.
pub fn registry() -> Vec<Figure<Results>> {
    vec![
        figure!(
            "fig04a",
            "Figure 4(a): engine response, ξ = 0.4, Ω = 1.2, σ = 2",
            "Settled response δ = β/β₀ of the stop-limited engine to β_c = β₀ sin 2πτ, by event-driven \
             integration of eqs. (A6)-(A8) (hybrid::engine_steady_state), with the closed form of \
             Appendix A (actuator::steady_state) dashed over it; the stops are at δ = ±1/σ.",
            |r| engine::fig4_data(r.fig4.first()?),
            |r, a| part(r.fig4.first(), a, engine::fig4)
        ),
        figure!(
            "fig04b",
            "Figure 4(b): engine response, ξ = 0.2, Ω = 0.6, σ = 1",
            "As figure 4(a), for ξ = 0.2, Ω = 0.6, σ = 1.",
            |r| engine::fig4_data(r.fig4.get(1)?),
            |r, a| part(r.fig4.get(1), a, engine::fig4)
        ),
        figure!(
            "fig04c",
            "Figure 4(c): engine response, ξ = 0.2, Ω = 1.0, σ = 0.5",
            "As figure 4(a), for ξ = 0.2 at resonance with σ = 0.5: the response is cusped (touches the \
             stops and leaves at once).",
            |r| engine::fig4_data(r.fig4.get(2)?),
            |r, a| part(r.fig4.get(2), a, engine::fig4)
        ),
        figure!(
            "fig05a",
            "Figure 5(a): inverse describing function, ξ = 0.4",
            "1/|N| against its phase 180° − ψ₁ for the engine with stops followed by γ = sin β \
             (eqs. 9, 16, 17; describing::figure5_paper, closed form of Appendix A with Gauss–Legendre \
             quadrature), at the report's stop angle β_l. Lines of constant σ = β₀/β_l over \
             Ω = ω/ωₙ = 0.2 … 2 and of constant Ω over σ = 0.25 … 3; each point is the default \
             (attracting) steady state; open circles mark other attracting steady states.",
            |r| engine::fig5_data(r.fig5.first()?),
            |r, a| part(r.fig5.first(), a, engine::fig5)
        ),
        figure!(
            "fig05b",
            "Figure 5(b): inverse describing function, ξ = 0.7",
            "As figure 5(a), for engine damping ξ = 0.7.",
            |r| engine::fig5_data(r.fig5.get(1)?),
            |r, a| part(r.fig5.get(1), a, engine::fig5)
        ),
        figure!(
            "fig08a",
            "Figure 8(a): linear stability boundaries, ξ = 0.7",
            "Exact boundaries of linear stability in the (μ, a₀) plane, μ = a₀/a₁, for engine frequencies \
             ωₙ = 2, 3, 4, 5 rad/s (linear::boundary_curve, parametrised by the crossing frequency). The \
             loop is stable inside each closed curve. Crosses: the paper's values at a₀ = 10.",
            |r| linear::fig8_data(r.fig8.first()?),
            |r, a| part(r.fig8.first(), a, linear::fig8)
        ),
        figure!(
            "fig08b",
            "Figure 8(b): linear stability boundaries, ξ = 0.4",
            "As figure 8(a), for engine damping ξ = 0.4.",
            |r| linear::fig8_data(r.fig8.get(1)?),
            |r, a| part(r.fig8.get(1), a, linear::fig8)
        ),
        figure!(
            "fig09",
            "Figure 9: gain-phase plot of G(jω), a₀ = 20",
            "|G(jω)| against its phase for G = (a₀ + a₁ s) A(s)/C(s) (eq. 24), a₀ = 20 and several rate \
             gains a₁; dots mark frequencies ω in rad/s.",
            |r| linear::fig9_data(&r.fig9.curves),
            |r, a| linear::fig9(&r.fig9, a)
        ),
        figure!(
            "fig10a",
            "Figure 10(a): limit cycle by the gain-phase construction, a₁ = 35 s",
            "G(jω) (eq. 24, black, frequency dots in rad/s) over the dimensioned inverse describing \
             function 1/N of the engine with stops (ωₙ = 2 rad/s, ξ = 0.4; default branch of N; \
             balance::overlay): dashed lines of constant ω, coloured lines of constant σ = β₀/β_l. A \
             limit cycle is where G(jω) meets the 1/N line of the same ω (eq. 28); the marked points are \
             the exact roots of balance::limit_cycles (filled: stable, open: unstable, by the sign of \
             the harmonic-balance Jacobian), labelled with the engine steady-state branch.",
            |r| overlay::fig10_data(r.fig10.as_ref()?.first()?),
            |r, a| part(r.fig10.as_ref().and_then(|v| v.first()), a, overlay::fig10)
        ),
        figure!(
            "fig10b",
            "Figure 10(b): limit cycles by the gain-phase construction, a₁ = 12 s",
            "As figure 10(a), for a₁ = 12 s. The stable cycle lies on the one-sided (symmetry-breaking) \
             branch of N, not on the default-branch lines drawn; the unstable one is on the dwell \
             branch, where G and the 1/N lines run nearly parallel (the paper reads σ = 1.5, ω = 0.8).",
            |r| overlay::fig10_data(r.fig10.as_ref()?.get(1)?),
            |r, a| part(r.fig10.as_ref().and_then(|v| v.get(1)), a, overlay::fig10)
        ),
        figure!(
            "fig11",
            "Figure 11: the four regions, ξ = 0.4, ωₙ = 3 rad/s, a₀ = 20",
            "Where a disturbance of amplitude ratio σ goes, for each rate gain (balance::region_map, \
             slowly-varying-amplitude picture: between consecutive limit cycles the amplitude moves \
             monotonically). Bands of a₁ by verdict: divergent (linearly unstable, no stable limit \
             cycle), stable below the unstable limit cycle (linearly stable; larger disturbances \
             diverge), stable limit cycle (linearly unstable; every motion settles on it). With the \
             limit-cycle curves of figure 12(b) for ωₙ = 3 rad/s and the linear boundary. a₀ = 20 with \
             ωₙ = 2 rad/s (the worked example) has no linearly stable a₁, so ωₙ = 3 rad/s is shown. The \
             narrow divergent strip near a₁ ≈ 41 s is where the stable limit cycle crosses the jump \
             band of N (the gap in the curve of figure 12(b)): the cycle leaves the engine's linear \
             branch at grazing and the touching branch (searched too where the two coexist) starts \
             only at a larger σ, so harmonic balance has no root there even on every engine branch \
             (dfstab limit-cycles --wn 3 --a1 41 --all-branches). That is a gap of the describing \
             function, not a divergence: the simulation there settles into a sustained oscillation \
             (dfstab simulate --wn 3 --a1 41).",
            |r| regions::fig11_data(r.fig11.as_ref()?),
            |r, a| part(r.fig11.as_ref(), a, |f, a| regions::fig11(f, fig11_curves(r), a))
        ),
        figure!(
            "fig12a",
            "Figure 12(a): nonlinear stability boundaries, ξ = 0.4, a₀ = 10",
            BOUNDARY_CAPTION,
            |r| boundary::boundary_data(&boundary_part(r, 0, 0)?),
            |r, a| part(boundary_part(r, 0, 0).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig12b",
            "Figure 12(b): nonlinear stability boundaries, ξ = 0.4, a₀ = 20",
            "As figure 12(a), for a₀ = 20.",
            |r| boundary::boundary_data(&boundary_part(r, 0, 1)?),
            |r, a| part(boundary_part(r, 0, 1).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig12c",
            "Figure 12(c): nonlinear stability boundaries, ξ = 0.4, a₀ = 30",
            "As figure 12(a), for a₀ = 30.",
            |r| boundary::boundary_data(&boundary_part(r, 0, 2)?),
            |r, a| part(boundary_part(r, 0, 2).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig12d",
            "Figure 12(d): nonlinear stability boundaries, ξ = 0.4, a₀ = 40",
            "As figure 12(a), for a₀ = 40.",
            |r| boundary::boundary_data(&boundary_part(r, 0, 3)?),
            |r, a| part(boundary_part(r, 0, 3).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig12e",
            "Figure 12(e): nonlinear stability boundaries, ξ = 0.4, a₀ = 50",
            "As figure 12(a), for a₀ = 50.",
            |r| boundary::boundary_data(&boundary_part(r, 0, 4)?),
            |r, a| part(boundary_part(r, 0, 4).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig13a",
            "Figure 13(a): nonlinear stability boundaries, ξ = 0.7, a₀ = 10",
            BOUNDARY_CAPTION,
            |r| boundary::boundary_data(&boundary_part(r, 1, 0)?),
            |r, a| part(boundary_part(r, 1, 0).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig13b",
            "Figure 13(b): nonlinear stability boundaries, ξ = 0.7, a₀ = 20",
            "As figure 13(a), for a₀ = 20.",
            |r| boundary::boundary_data(&boundary_part(r, 1, 1)?),
            |r, a| part(boundary_part(r, 1, 1).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig13c",
            "Figure 13(c): nonlinear stability boundaries, ξ = 0.7, a₀ = 30",
            "As figure 13(a), for a₀ = 30.",
            |r| boundary::boundary_data(&boundary_part(r, 1, 2)?),
            |r, a| part(boundary_part(r, 1, 2).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig13d",
            "Figure 13(d): nonlinear stability boundaries, ξ = 0.7, a₀ = 40",
            "As figure 13(a), for a₀ = 40.",
            |r| boundary::boundary_data(&boundary_part(r, 1, 3)?),
            |r, a| part(boundary_part(r, 1, 3).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "fig13e",
            "Figure 13(e): nonlinear stability boundaries, ξ = 0.7, a₀ = 50",
            "As figure 13(a), for a₀ = 50.",
            |r| boundary::boundary_data(&boundary_part(r, 1, 4)?),
            |r, a| part(boundary_part(r, 1, 4).as_ref(), a, boundary::boundary)
        ),
        figure!(
            "dferror",
            "How far the describing function is off: predicted against exact orbits",
            "Every simulation checkpoint of figures 12-13 for which the exact periodic orbit was \
             found (dfstab::time::orbit: Newton on the Poincaré return map of the nonlinear closed loop, \
             with its Floquet multipliers): its amplitude ratio σ (left) and frequency ω (right) \
             against the harmonic-balance prediction, log axes; on the diagonal the describing \
             function is exact. Filled green: a stable prediction whose exact orbit is stable; open \
             red: a stable prediction whose exact orbit is unstable (the motion does not settle \
             on it); blue crosses: an unstable prediction and the saddle cycle found at the \
             simulated basin threshold.",
            |r| df_error::df_error_data(r.checkpoints.as_deref()?),
            |r, a| df_error::df_error(r.checkpoints.as_deref().unwrap_or(&[]), a)
        ),
        figure!(
            "margins",
            "Stability margins with the stops: linear, describing function, time domain",
            "The margins of the worked example and of linearly stable designs (the margins \
             section's table; dfstab::margins): left, the gain margins in dB, the factor on the \
             whole open loop at which the loop loses stability upward (above 0 dB) and downward \
             (below); right, the delay margin, the smallest extra delay between the autopilot and \
             the engine command that destabilises. Circles: the linear loop (the engine without its \
             stops, exact crossings); squares: the describing function (the first limit cycle \
             with σ ≤ 1); triangles: the time domain (bisection on 300 s runs from e(0) = β_l, \
             SAVANT's practice). A kind without a finite margin has no mark: the worked example \
             (first column) is linearly unstable and has its limit cycle instead.",
            |r| margins::margins_data(r.margins.as_deref()?),
            |r, a| margins::margins(r.margins.as_deref().unwrap_or(&[]), a)
        ),
        figure!(
            "exact12a",
            "Exact figure 12(a): exact and describing-function cycles, ξ = 0.4, a₀ = 10",
            EXACT_CAPTION,
            |r| exact::exact_data(&exact_part(r, 0, 0)?),
            |r, a| part(exact_part(r, 0, 0).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact12b",
            "Exact figure 12(b): exact and describing-function cycles, ξ = 0.4, a₀ = 20",
            "As the exact figure 12(a), for a₀ = 20.",
            |r| exact::exact_data(&exact_part(r, 0, 1)?),
            |r, a| part(exact_part(r, 0, 1).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact12c",
            "Exact figure 12(c): exact and describing-function cycles, ξ = 0.4, a₀ = 30",
            "As the exact figure 12(a), for a₀ = 30.",
            |r| exact::exact_data(&exact_part(r, 0, 2)?),
            |r, a| part(exact_part(r, 0, 2).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact12d",
            "Exact figure 12(d): exact and describing-function cycles, ξ = 0.4, a₀ = 40",
            "As the exact figure 12(a), for a₀ = 40.",
            |r| exact::exact_data(&exact_part(r, 0, 3)?),
            |r, a| part(exact_part(r, 0, 3).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact12e",
            "Exact figure 12(e): exact and describing-function cycles, ξ = 0.4, a₀ = 50",
            "As the exact figure 12(a), for a₀ = 50.",
            |r| exact::exact_data(&exact_part(r, 0, 4)?),
            |r, a| part(exact_part(r, 0, 4).as_ref(), a, exact::exact)
        ),
        figure!(
            "exacterr12",
            "Exact figure 12: the describing function's error along the exact branches, ξ = 0.4",
            "Relative error of the describing function along every exact branch of the exact \
             figure 12 against a₁: σ_DF/σ − 1 (top) and ω_DF/ω − 1 (bottom) in per cent, one \
             column per a₀, one colour per ωₙ (the describing-function branch that seeded the exact \
             branch, interpolated linearly in a₁ where it covers the exact point; paper::exact::DfError). \
             Errors beyond ±100 % are drawn at the edge; the values are in the CSV.",
            |r| exact::error_data(exact_fig(r, 0)?),
            |r, a| part(exact_fig(r, 0), a, |f, a| exact::error(
                f,
                &r.parameters.boundary_a0,
                r.parameters.boundary_a1_max,
                a
            ))
        ),
        figure!(
            "exact13a",
            "Exact figure 13(a): exact and describing-function cycles, ξ = 0.7, a₀ = 10",
            EXACT_CAPTION,
            |r| exact::exact_data(&exact_part(r, 1, 0)?),
            |r, a| part(exact_part(r, 1, 0).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact13b",
            "Exact figure 13(b): exact and describing-function cycles, ξ = 0.7, a₀ = 20",
            "As the exact figure 13(a), for a₀ = 20.",
            |r| exact::exact_data(&exact_part(r, 1, 1)?),
            |r, a| part(exact_part(r, 1, 1).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact13c",
            "Exact figure 13(c): exact and describing-function cycles, ξ = 0.7, a₀ = 30",
            "As the exact figure 13(a), for a₀ = 30.",
            |r| exact::exact_data(&exact_part(r, 1, 2)?),
            |r, a| part(exact_part(r, 1, 2).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact13d",
            "Exact figure 13(d): exact and describing-function cycles, ξ = 0.7, a₀ = 40",
            "As the exact figure 13(a), for a₀ = 40.",
            |r| exact::exact_data(&exact_part(r, 1, 3)?),
            |r, a| part(exact_part(r, 1, 3).as_ref(), a, exact::exact)
        ),
        figure!(
            "exact13e",
            "Exact figure 13(e): exact and describing-function cycles, ξ = 0.7, a₀ = 50",
            "As the exact figure 13(a), for a₀ = 50.",
            |r| exact::exact_data(&exact_part(r, 1, 4)?),
            |r, a| part(exact_part(r, 1, 4).as_ref(), a, exact::exact)
        ),
        figure!(
            "exacterr13",
            "Exact figure 13: the describing function's error along the exact branches, ξ = 0.7",
            "Relative error of the describing function along every exact branch of the exact \
             figure 13 against a₁: σ_DF/σ − 1 (top) and ω_DF/ω − 1 (bottom) in per cent, one \
             column per a₀, one colour per ωₙ (the describing-function branch that seeded the exact \
             branch, interpolated linearly in a₁ where it covers the exact point; paper::exact::DfError). \
             Errors beyond ±100 % are drawn at the edge; the values are in the CSV.",
            |r| exact::error_data(exact_fig(r, 1)?),
            |r, a| part(exact_fig(r, 1), a, |f, a| exact::error(
                f,
                &r.parameters.boundary_a0,
                r.parameters.boundary_a1_max,
                a
            ))
        ),
        figure!(
            "nichols",
            "Nichols chart of the linear loop E(s) G(s)",
            "Gain in dB against phase of the open loop with the linear engine E = ωₙ²/(s² + 2ξωₙ s + ωₙ²), \
             ξ = 0.4, ωₙ = 2 rad/s, a₀ = 20. Red crosses: the critical points (0 dB, -180° + k 360°).",
            |r| linear::nichols_data(&r.nichols),
            |r, a| linear::nichols(&r.nichols, a)
        ),
        figure!(
            "rootlocus",
            "Root locus of the linear loop, a₁ from 0 to 100 s",
            "Closed-loop roots as the rate gain a₁ grows from 0 (squares) to 100 s (dots), a₀ = 20, \
             ωₙ = 2 rad/s, ξ = 0.4; circles: finite end points as a₁ → ∞.",
            |r| linear::root_locus_data(&r.root_locus),
            |r, a| linear::root_locus(&r.root_locus, a)
        ),
    ]
}
