//! Figures of the reports, drawn with `plotters` from library results (they compute nothing).
//!
//! Every figure is one entry of a registry: an id (the file stem), a title, a caption, a function
//! giving the data behind the figure as a CSV [`Table`] (or `None` when the analysis it needs is not
//! in the results: the figure is then left out), and a drawing function for the SVG and one for the
//! bitmap backend. A [`Figure<R>`] reads a result of type `R`: [`registry`] holds the paper's
//! figures, read from a [`Results`], [`loop_figures::registry`] those of `report --loop`, read from
//! a [`dfstab::loop_report::LoopReport`]. The drawing functions themselves ([`figures`],
//! [`loop_figures`]) take the library result they draw (an engine waveform, boundary curves with
//! their checkpoints, a root locus, ...); the registry's closures adapt the whole result to them.
//! [`render_all`] renders every available figure of a registry (in parallel) to SVG text, PNG bytes
//! and CSV text.
//!
//! # Adding a figure
//!
//! 1. Put the analysis result into [`Results`] as an `Option` field (`pub fig5: Option<Fig5>`), filled
//!    by `report::results::compute` (inside its `rayon::join` tree; bump `ANALYSES` for the
//!    progress bar). Plots must not run analyses.
//! 2. In [`figures`] (or a module of its own beside it), write `pub fn fig5_data(f: &Fig5) ->
//!    Option<Table>` and `pub fn fig5<DB: DrawingBackend>(f: &Fig5, root: &DrawingArea<DB, Shift>)
//!    -> Draw where DB::ErrorType: 'static` (copy `fig9` for a gain-phase plot: log axis, dots,
//!    labels): they take the result they draw, not the whole report.
//! 3. Add one `figure!("fig05a", "title", "caption", |r| figures::fig5_data(r.fig5.as_ref()?),
//!    |r, a| part(r.fig5.as_ref(), a, figures::fig5))` entry to [`registry`] in page order (`part`
//!    draws nothing when the field is `None`). The SVG/PNG/CSV files, `results.json`'s `figures`
//!    list, the page (with its contents entry and self-check) and the tests
//!    (`tests/report_cli.rs` checks every listed file; add the id to `EXPECTED_FIGURES` there)
//!    follow.
//! 4. For a number the paper states, add a `CheckSpec` to `report::checks::SPECS` whose `value`
//!    reads the new field (or replace the `|_| None` of a pending row).
//!
//! Text is drawn with the DejaVu Sans font compiled into the binary ([`font`]), so PNGs look the same
//! on every machine. SVGs name the font family `DejaVu Sans, sans-serif`; text positions in them are
//! laid out with the same font metrics.

pub mod exact;
pub mod figures;
pub mod font;
pub mod loop_figures;
pub mod study;

use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;

use crate::report::results::Results;

/// Pixel size of every figure.
pub const SIZE: (u32, u32) = (1000, 700);

/// The data behind a figure, as CSV columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names (with units).
    pub header: Vec<&'static str>,
    /// Rows of formatted values.
    pub rows: Vec<Vec<String>>,
}

/// Drawing on an SVG canvas.
pub type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// Drawing on an RGB bitmap.
pub type PngArea<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// One figure of a report, drawn from a result of type `R` (the paper's [`Results`] by default;
/// [`loop_figures`] draws a [`dfstab::loop_report::LoopReport`]).
pub struct Figure<R = Results> {
    /// File stem (`fig08a` gives `fig08a.svg`, `fig08a.png`, `fig08a.csv`).
    pub id: &'static str,
    /// Title shown above the figure in the page.
    pub title: &'static str,
    /// What the figure shows and how it was computed.
    pub caption: &'static str,
    /// The data behind the figure; `None` when its analysis is not available.
    pub data: fn(&R) -> Option<Table>,
    /// Draws the figure on an SVG canvas.
    pub draw_svg: fn(&R, &SvgArea<'_>) -> anyhow::Result<()>,
    /// Draws the figure on a bitmap.
    pub draw_png: fn(&R, &PngArea<'_>) -> anyhow::Result<()>,
}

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

/// A [`Figure`] from an id, a title, a caption, a data closure `|r| ...` and a drawing closure
/// `|r, area| ...` (used for both backends, so it must call a function generic in the backend).
macro_rules! figure {
    ($id:expr, $title:expr, $caption:expr, |$r:ident| $data:expr, |$r2:ident, $a:ident| $draw:expr) => {
        Figure {
            id: $id,
            title: $title,
            caption: $caption,
            data: |$r| $data,
            draw_svg: |$r2, $a| $draw,
            draw_png: |$r2, $a| $draw,
        }
    };
}

/// Draws `f` on `area` when the part `part` is there (nothing otherwise).
fn part<T, A>(
    part: Option<&T>,
    area: &A,
    f: impl Fn(&T, &A) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    part.map_or(Ok(()), |p| f(p, area))
}

/// Part `j` (attitude gain index) of figure 12 (`k = 0`) or 13 (`k = 1`): the curves of that
/// `(xi, a0)` and their checkpoints; `None` when the boundaries were not computed.
fn boundary_part(r: &Results, k: usize, j: usize) -> Option<figures::BoundaryPart<'_>> {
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
    Some(figures::BoundaryPart {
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

/// Every figure of the report, in page order. Add a figure here (and its two functions in
/// [`figures`]) and the report, the files and the tests pick it up.
pub fn registry() -> Vec<Figure> {
    vec![
        figure!(
            "fig04a",
            "Figure 4(a): engine response, ξ = 0.4, Ω = 1.2, σ = 2",
            "Settled response δ = β/β₀ of the stop-limited engine to β_c = β₀ sin 2πτ, by event-driven \
             integration of eqs. (A6)-(A8) (hybrid::engine_steady_state), with the closed form of \
             Appendix A (actuator::steady_state) dashed over it; the stops are at δ = ±1/σ.",
            |r| figures::fig4_data(r.fig4.first()?),
            |r, a| part(r.fig4.first(), a, figures::fig4)
        ),
        figure!(
            "fig04b",
            "Figure 4(b): engine response, ξ = 0.2, Ω = 0.6, σ = 1",
            "As figure 4(a), for ξ = 0.2, Ω = 0.6, σ = 1.",
            |r| figures::fig4_data(r.fig4.get(1)?),
            |r, a| part(r.fig4.get(1), a, figures::fig4)
        ),
        figure!(
            "fig04c",
            "Figure 4(c): engine response, ξ = 0.2, Ω = 1.0, σ = 0.5",
            "As figure 4(a), for ξ = 0.2 at resonance with σ = 0.5: the response is cusped (touches the \
             stops and leaves at once).",
            |r| figures::fig4_data(r.fig4.get(2)?),
            |r, a| part(r.fig4.get(2), a, figures::fig4)
        ),
        figure!(
            "fig05a",
            "Figure 5(a): inverse describing function, ξ = 0.4",
            "1/|N| against its phase 180° − ψ₁ for the engine with stops followed by γ = sin β \
             (eqs. 9, 16, 17; describing::figure5_paper, closed form of Appendix A with Gauss–Legendre \
             quadrature), at the report's stop angle β_l. Lines of constant σ = β₀/β_l over \
             Ω = ω/ωₙ = 0.2 … 2 and of constant Ω over σ = 0.25 … 3; each point is the default \
             (attracting) steady state; open circles mark other attracting steady states.",
            |r| figures::fig5_data(r.fig5.first()?),
            |r, a| part(r.fig5.first(), a, figures::fig5)
        ),
        figure!(
            "fig05b",
            "Figure 5(b): inverse describing function, ξ = 0.7",
            "As figure 5(a), for engine damping ξ = 0.7.",
            |r| figures::fig5_data(r.fig5.get(1)?),
            |r, a| part(r.fig5.get(1), a, figures::fig5)
        ),
        figure!(
            "fig08a",
            "Figure 8(a): linear stability boundaries, ξ = 0.7",
            "Exact boundaries of linear stability in the (μ, a₀) plane, μ = a₀/a₁, for engine frequencies \
             ωₙ = 2, 3, 4, 5 rad/s (linear::boundary_curve, parametrised by the crossing frequency). The \
             loop is stable inside each closed curve. Crosses: the paper's values at a₀ = 10.",
            |r| figures::fig8_data(r.fig8.first()?),
            |r, a| part(r.fig8.first(), a, figures::fig8)
        ),
        figure!(
            "fig08b",
            "Figure 8(b): linear stability boundaries, ξ = 0.4",
            "As figure 8(a), for engine damping ξ = 0.4.",
            |r| figures::fig8_data(r.fig8.get(1)?),
            |r, a| part(r.fig8.get(1), a, figures::fig8)
        ),
        figure!(
            "fig09",
            "Figure 9: gain-phase plot of G(jω), a₀ = 20",
            "|G(jω)| against its phase for G = (a₀ + a₁ s) A(s)/C(s) (eq. 24), a₀ = 20 and several rate \
             gains a₁; dots mark frequencies ω in rad/s.",
            |r| figures::fig9_data(&r.fig9.curves),
            |r, a| figures::fig9(&r.fig9, a)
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
            |r| figures::fig10_data(r.fig10.as_ref()?.first()?),
            |r, a| part(r.fig10.as_ref().and_then(|v| v.first()), a, figures::fig10)
        ),
        figure!(
            "fig10b",
            "Figure 10(b): limit cycles by the gain-phase construction, a₁ = 12 s",
            "As figure 10(a), for a₁ = 12 s. The stable cycle lies on the one-sided (symmetry-breaking) \
             branch of N, not on the default-branch lines drawn; the unstable one is on the dwell \
             branch, where G and the 1/N lines run nearly parallel (the paper reads σ = 1.5, ω = 0.8).",
            |r| figures::fig10_data(r.fig10.as_ref()?.get(1)?),
            |r, a| part(r.fig10.as_ref().and_then(|v| v.get(1)), a, figures::fig10)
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
            |r| figures::fig11_data(r.fig11.as_ref()?),
            |r, a| part(r.fig11.as_ref(), a, |f, a| figures::fig11(f, fig11_curves(r), a))
        ),
        figure!(
            "fig12a",
            "Figure 12(a): nonlinear stability boundaries, ξ = 0.4, a₀ = 10",
            BOUNDARY_CAPTION,
            |r| figures::boundary_data(&boundary_part(r, 0, 0)?),
            |r, a| part(boundary_part(r, 0, 0).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig12b",
            "Figure 12(b): nonlinear stability boundaries, ξ = 0.4, a₀ = 20",
            "As figure 12(a), for a₀ = 20.",
            |r| figures::boundary_data(&boundary_part(r, 0, 1)?),
            |r, a| part(boundary_part(r, 0, 1).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig12c",
            "Figure 12(c): nonlinear stability boundaries, ξ = 0.4, a₀ = 30",
            "As figure 12(a), for a₀ = 30.",
            |r| figures::boundary_data(&boundary_part(r, 0, 2)?),
            |r, a| part(boundary_part(r, 0, 2).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig12d",
            "Figure 12(d): nonlinear stability boundaries, ξ = 0.4, a₀ = 40",
            "As figure 12(a), for a₀ = 40.",
            |r| figures::boundary_data(&boundary_part(r, 0, 3)?),
            |r, a| part(boundary_part(r, 0, 3).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig12e",
            "Figure 12(e): nonlinear stability boundaries, ξ = 0.4, a₀ = 50",
            "As figure 12(a), for a₀ = 50.",
            |r| figures::boundary_data(&boundary_part(r, 0, 4)?),
            |r, a| part(boundary_part(r, 0, 4).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig13a",
            "Figure 13(a): nonlinear stability boundaries, ξ = 0.7, a₀ = 10",
            BOUNDARY_CAPTION,
            |r| figures::boundary_data(&boundary_part(r, 1, 0)?),
            |r, a| part(boundary_part(r, 1, 0).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig13b",
            "Figure 13(b): nonlinear stability boundaries, ξ = 0.7, a₀ = 20",
            "As figure 13(a), for a₀ = 20.",
            |r| figures::boundary_data(&boundary_part(r, 1, 1)?),
            |r, a| part(boundary_part(r, 1, 1).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig13c",
            "Figure 13(c): nonlinear stability boundaries, ξ = 0.7, a₀ = 30",
            "As figure 13(a), for a₀ = 30.",
            |r| figures::boundary_data(&boundary_part(r, 1, 2)?),
            |r, a| part(boundary_part(r, 1, 2).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig13d",
            "Figure 13(d): nonlinear stability boundaries, ξ = 0.7, a₀ = 40",
            "As figure 13(a), for a₀ = 40.",
            |r| figures::boundary_data(&boundary_part(r, 1, 3)?),
            |r, a| part(boundary_part(r, 1, 3).as_ref(), a, figures::boundary)
        ),
        figure!(
            "fig13e",
            "Figure 13(e): nonlinear stability boundaries, ξ = 0.7, a₀ = 50",
            "As figure 13(a), for a₀ = 50.",
            |r| figures::boundary_data(&boundary_part(r, 1, 4)?),
            |r, a| part(boundary_part(r, 1, 4).as_ref(), a, figures::boundary)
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
            |r| figures::df_error_data(r.checkpoints.as_deref()?),
            |r, a| figures::df_error(r.checkpoints.as_deref().unwrap_or(&[]), a)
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
            |r| figures::nichols_data(&r.nichols),
            |r, a| figures::nichols(&r.nichols, a)
        ),
        figure!(
            "rootlocus",
            "Root locus of the linear loop, a₁ from 0 to 100 s",
            "Closed-loop roots as the rate gain a₁ grows from 0 (squares) to 100 s (dots), a₀ = 20, \
             ωₙ = 2 rad/s, ξ = 0.4; circles: finite end points as a₁ → ∞.",
            |r| figures::root_locus_data(&r.root_locus),
            |r, a| figures::root_locus(&r.root_locus, a)
        ),
    ]
}

/// A figure rendered to its three files.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// File stem.
    pub id: &'static str,
    /// Title.
    pub title: &'static str,
    /// Caption.
    pub caption: &'static str,
    /// SVG document.
    pub svg: String,
    /// PNG file.
    pub png: Vec<u8>,
    /// CSV of the data.
    pub csv: String,
}

/// Renders one figure; `None` when its data are not in the results.
pub fn render<R>(fig: &Figure<R>, r: &R) -> Option<anyhow::Result<Rendered>> {
    let table = (fig.data)(r)?;
    Some(
        (|| {
            font::register()?;
            let csv = crate::common::to_csv(&table.header, &table.rows)?;
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
                root.fill(&WHITE)?;
                (fig.draw_svg)(r, &root)?;
                root.present()?;
            }
            let svg = font::name_font_in_svg(&svg);
            let mut rgb = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
                root.fill(&WHITE)?;
                (fig.draw_png)(r, &root)?;
                root.present()?;
            }
            let png = encode_png(&rgb, SIZE)?;
            Ok(Rendered {
                id: fig.id,
                title: fig.title,
                caption: fig.caption,
                svg,
                png,
                csv,
            })
        })()
        .map_err(|e: anyhow::Error| e.context(format!("figure {}", fig.id))),
    )
}

/// Renders every available figure of `figs` (the paper's [`registry`], or
/// [`loop_figures::registry`]) in parallel, in registry order; `tick` is called once per figure.
pub fn render_all<R: Sync>(
    figs: &[Figure<R>],
    r: &R,
    tick: &(dyn Fn(&str) + Sync),
) -> anyhow::Result<Vec<Rendered>> {
    figs.par_iter()
        .filter_map(|f| {
            let out = render(f, r);
            tick(f.id);
            out
        })
        .collect()
}

/// Encodes an RGB8 buffer as PNG: adaptive filtering (per row, the filter with the smallest
/// output) and deflate level 1. On the report's 24 figures this encodes in a quarter of the time
/// of the default level 6 with the fixed `Sub` filter (87 ms against 394 ms on one core here) for
/// files 16 % larger (2.07 MB against 1.78 MB in all).
pub(crate) fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_filter(png::Filter::Adaptive);
        enc.set_deflate_compression(png::DeflateCompression::Level(1));
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figure_ids_are_unique_file_stems() {
        let figs = registry();
        let mut ids: Vec<&str> = figs.iter().map(|f| f.id).collect();
        assert!(ids
            .iter()
            .all(|id| !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric())));
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), figs.len());
        // The loop report's files live in the same kind of folder: no stem may be shared.
        let loop_ids: Vec<&str> = loop_figures::registry().iter().map(|f| f.id).collect();
        assert!(loop_ids
            .iter()
            .all(|id| !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric())));
        assert!(loop_ids.iter().all(|id| !ids.contains(id)), "{loop_ids:?}");
    }
}
