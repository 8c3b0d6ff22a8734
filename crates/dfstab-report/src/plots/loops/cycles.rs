//! The nonlinear figures of a loop's report: the element's describing function, the limit cycles
//! against the gain with the boundary branches, and a predicted cycle in the time domain with its
//! exact orbit. They draw the library's results; nothing is computed here.

use dfstab::balance::{Branch, Stability};
use dfstab::feedback::LoopCase;
use dfstab::loop_report::{CycleRun, DfLine, Sample};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::{enum_name, num, sig};
use crate::plots::layout::{plot_rect, Body, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{
    branch_stroke, color, font, linear_mark, padded, panel_chart, standard_mesh, tick, CAPTION,
    LINE,
};
use crate::plots::{DrawError, Drawn, Table};

// ---------------------------------------------------------------------------------------------
// Describing function

/// Data of the describing-function figure: every point of every line.
pub fn df_data(dfl: &[DfLine]) -> Option<Table> {
    let rows = dfl
        .iter()
        .flat_map(|l| {
            l.points.iter().map(|p| {
                vec![
                    num(p.w),
                    num(p.amplitude),
                    num(p.sigma),
                    p.value.branch.to_string(),
                    p.value.attracting.to_string(),
                    num(p.value.n.re),
                    num(p.value.n.im),
                    num(p.value.n_mag()),
                    num(p.value.n_phase_deg()),
                ]
            })
        })
        .collect();
    Some(Table {
        header: vec![
            "w_rad_s",
            "amplitude",
            "sigma",
            "branch",
            "attracting",
            "n_re",
            "n_im",
            "n_mag",
            "n_phase_deg",
        ],
        rows,
    })
}

/// The marker of a branch of the describing function other than the first at an amplitude.
fn other_branch(col: RGBColor) -> Mark {
    Mark::open(Shape::Circle, 3, col, 1)
}

/// One panel of the describing-function figure (`k` 0: `|N|`, 1: its phase), `head` room (a
/// share of the range) above the curves.
fn df_body<DB: DrawingBackend>(
    dfl: &[DfLine],
    kind: &str,
    (a0, a1): (f64, f64),
    k: usize,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let y = |p: &dfstab::loop_report::DfSample| {
        if k == 0 {
            p.value.n_mag()
        } else {
            p.value.n_phase_deg()
        }
    };
    let (y0, y1) =
        padded(dfl.iter().flat_map(|l| l.points.iter()).map(y), 0.06).unwrap_or((-1.0, 1.0));
    let y1 = y1 + head * (y1 - y0);
    let mut chart = ChartBuilder::on(area)
        .caption(
            if k == 0 {
                format!("Describing function of the {kind}: |N|")
            } else {
                "phase of N".to_string()
            },
            font(CAPTION - 4),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((a0..a1).log_scale(), y0..y1)?;
    standard_mesh(
        &mut chart,
        "amplitude of the element's input",
        if k == 0 { "|N|" } else { "phase  [deg]" },
    )?;
    for (i, l) in dfl.iter().enumerate() {
        let col = color(i);
        // The first branch at each amplitude, as a line; the others as circles.
        let mut first: Vec<(f64, f64)> = Vec::new();
        let mut others: Vec<(f64, f64)> = Vec::new();
        let mut last_a = f64::NAN;
        for p in &l.points {
            let xy = (p.amplitude, y(p));
            if p.amplitude.to_bits() == last_a.to_bits() {
                others.push(xy);
            } else {
                first.push(xy);
                last_a = p.amplitude;
            }
        }
        Stroke::solid(col, LINE).draw(&mut chart, first)?;
        chart.draw_series(others.into_iter().map(|p| other_branch(col).at(p)))?;
    }
    Ok(Body::new(plot_rect(&chart, area)))
}

/// `|N|` (top) and its phase (bottom) against the amplitude (log axis), one colour per frequency;
/// the legend in the top panel, where it covers no curve.
pub fn df<DB: DrawingBackend>(dfl: &[DfLine], kind: &str, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let all = || dfl.iter().flat_map(|l| l.points.iter());
    let (a0, a1) = all()
        .map(|p| p.amplitude)
        .filter(|a| *a > 0.0 && a.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if a0.is_nan() || a1.is_nan() || a0 >= a1 {
        return Ok(Layout::default());
    }
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let mut legend = Legend::new();
    for (i, l) in dfl.iter().enumerate() {
        legend.add(
            Key::Line(Stroke::solid(color(i), LINE)),
            if dfl.len() > 1 {
                format!("ω = {} rad/s", sig(l.w, 3))
            } else {
                "N (independent of ω)".to_string()
            },
        );
    }
    let multi = dfl.iter().any(|l| {
        l.points
            .windows(2)
            .any(|w| w[0].amplitude.to_bits() == w[1].amplitude.to_bits())
    });
    if multi {
        legend.add(
            Key::Mark(other_branch(RGBColor(90, 90, 90))),
            "another steady state at the same amplitude",
        );
    }
    let none = Legend::new();
    const HEAD: [f64; 5] = [0.0, 0.15, 0.3, 0.5, 0.8];
    let t = panel!(&top, &legend, HEAD.len(), |a, i| {
        df_body(dfl, kind, (a0, a1), 0, a, HEAD[i])
    });
    let b = panel!(&bottom, &none, 1, |a, _i| {
        df_body(dfl, kind, (a0, a1), 1, a, 0.0)
    });
    Ok(Layout { panels: vec![t, b] })
}

// ---------------------------------------------------------------------------------------------
// Limit cycles against the gain

/// Data of the limit-cycle figure: the sweep's cycles, the boundary points, the linear crossings.
pub fn cycles_data(
    sweep: &[LoopCase],
    bounds: Option<(&[Branch], &[f64])>,
    scale: f64,
) -> Option<Table> {
    let mut rows = Vec::new();
    for c in sweep {
        for l in &c.limit_cycles.cycles {
            rows.push(vec![
                "sweep".into(),
                num(c.gain),
                num(l.sigma * scale),
                num(l.w),
                enum_name(l.stability),
                l.branch.to_string(),
            ]);
        }
    }
    if let Some((branches, linear)) = bounds {
        for (i, b) in branches.iter().enumerate() {
            for p in &b.points {
                rows.push(vec![
                    format!("boundary_{i}"),
                    num(p.a1),
                    num(p.sigma * scale),
                    num(p.w),
                    enum_name(p.stability),
                    p.branch.to_string(),
                ]);
            }
        }
        for &k in linear {
            rows.push(vec![
                "linear".into(),
                num(k),
                "0".into(),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    Some(Table {
        header: vec![
            "kind",
            "gain",
            "amplitude",
            "w_rad_s",
            "stability",
            "df_branch",
        ],
        rows,
    })
}

/// Runs of one stability along a branch as `(gain, value)`; the point where it changes belongs
/// to both runs.
pub(super) fn runs_by_stability(
    pts: &[dfstab::balance::CurvePoint],
    y: impl Fn(&dfstab::balance::CurvePoint) -> f64,
) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for p in pts {
        let xy = (p.a1, y(p));
        let stable = match p.stability {
            Stability::Stable => true,
            Stability::Unstable => false,
            Stability::Indeterminate => out.last().is_none_or(|r| r.0),
        };
        match out.last_mut() {
            Some(run) if run.0 == stable => run.1.push(xy),
            Some(run) => {
                let last = *run.1.last().expect("runs are non-empty");
                out.push((stable, vec![last, xy]));
            }
            None => out.push((stable, vec![xy])),
        }
    }
    out
}

/// One boundary branch in colour `col` up to the gain `x1`, `y` of each point: solid where
/// stable, dashed where not ([`runs_by_stability`]).
pub(super) fn draw_branch<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    b: &Branch,
    col: RGBColor,
    y: impl Fn(&dfstab::balance::CurvePoint) -> f64,
    x1: f64,
) -> Result<(), DrawError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    for (stable, run) in runs_by_stability(&b.points, y) {
        let run: Vec<(f64, f64)> = run.into_iter().filter(|p| p.0 <= x1).collect();
        branch_stroke(col, stable).draw(chart, run)?;
    }
    Ok(())
}

/// The marker of a limit cycle of the sweep by its stability: filled circle stable, open circle
/// unstable, grey cross indeterminate (the harmonic-balance Jacobian vanishes).
pub fn cycle_mark(s: Stability) -> Mark {
    match s {
        Stability::Stable => Mark::filled(Shape::Circle, 4, BLACK),
        Stability::Unstable => Mark::open(Shape::Circle, 4, BLACK, 2),
        Stability::Indeterminate => Mark::open(Shape::Cross, 4, INDETERMINATE_GREY, 2),
    }
}

const INDETERMINATE_GREY: RGBColor = RGBColor(110, 110, 110);
const VERTICAL_GREY: RGBColor = RGBColor(120, 120, 120);

/// The sweep's cases at a gain where the linearised loop crosses the imaginary axis (within
/// `1e-9` relative of a linear crossing): there the linear gain balances on its own and every
/// small amplitude is a solution of harmonic balance, so the search returns a continuum of
/// indeterminate cycles (drawn as one line; the case's other cycles as usual). Their indices in
/// `sweep`.
pub fn at_linear_crossings(sweep: &[LoopCase], linear: &[f64]) -> Vec<usize> {
    sweep
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            linear
                .iter()
                .any(|&k| (c.gain - k).abs() <= 1e-9 * k.abs().max(1.0))
        })
        .map(|(i, _)| i)
        .collect()
}

/// One panel of the limit-cycle figure (`k` 0: amplitude, 1: frequency), `head` room (a factor)
/// above the cycles.
#[allow(clippy::too_many_arguments)]
fn cycles_body<DB: DrawingBackend>(
    sweep: &[LoopCase],
    bounds: Option<(&[Branch], &[f64])>,
    scale: f64,
    (gain, gain_name): (f64, &str),
    x1: f64,
    k: usize,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let val = |sigma: f64, w: f64| if k == 0 { sigma * scale } else { w };
    let linear = bounds.map_or(&[][..], |(_, l)| l);
    let degenerate = at_linear_crossings(sweep, linear);
    // At a linear crossing the indeterminate cycles are the continuum, drawn as one line.
    let continuum = |i: usize, l: &dfstab::balance::LimitCycle| {
        degenerate.contains(&i) && l.stability == Stability::Indeterminate
    };
    let sweep_pts = || {
        sweep.iter().enumerate().flat_map(move |(i, c)| {
            c.limit_cycles
                .cycles
                .iter()
                .filter(move |l| !continuum(i, l))
                .map(move |l| (c.gain, val(l.sigma, l.w), l.stability))
        })
    };
    let branch_pts = bounds
        .into_iter()
        .flat_map(|(b, _)| b.iter())
        .flat_map(|b| b.points.iter())
        .filter(|p| p.a1 <= x1)
        .map(|p| val(p.sigma, p.w));
    let top_v = sweep_pts()
        .map(|p| p.1)
        .chain(branch_pts)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let y1 = if top_v > 0.0 { top_v * head } else { 1.0 };
    let mut chart = panel_chart(
        area,
        if k == 0 {
            "Limit cycles: amplitude of e"
        } else {
            "frequency"
        },
        (0.0..x1, -0.03 * y1..y1),
        format!("gain {gain_name}"),
        if k == 0 { "amplitude" } else { "ω  [rad/s]" },
    )?;
    Stroke::dashed(VERTICAL_GREY, 1, 6, 4)
        .draw(&mut chart, vec![(gain, -0.03 * y1), (gain, y1)])?;
    if let Some((branches, linear)) = bounds {
        for (i, b) in branches.iter().enumerate() {
            draw_branch(&mut chart, b, color(i), |p| val(p.sigma, p.w), x1)?;
        }
        if k == 0 {
            chart.draw_series(
                linear
                    .iter()
                    .filter(|&&a| a <= x1)
                    .map(|&a| linear_mark(BLACK).at((a, 0.0))),
            )?;
        }
    }
    // The continuum at a linear crossing: one thin dotted line over the amplitudes found.
    for &i in &degenerate {
        let c = &sweep[i];
        let vs = c
            .limit_cycles
            .cycles
            .iter()
            .filter(|l| continuum(i, l))
            .map(|l| val(l.sigma, l.w))
            .filter(|v| v.is_finite());
        let (lo, hi) = vs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if lo <= hi {
            continuum_stroke().draw(&mut chart, vec![(c.gain, lo), (c.gain, hi.max(lo))])?;
        }
    }
    chart.draw_series(sweep_pts().map(|(g, v, s)| cycle_mark(s).at((g, v))))?;
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The line drawn over the continuum of cycles at a linear crossing.
fn continuum_stroke() -> Stroke {
    Stroke::dashed(INDETERMINATE_GREY, 2, 2, 3)
}

/// Amplitude (top) and frequency (bottom) of the limit cycles against the gain: the boundary
/// branches (solid stable, dashed unstable), the sweep's cycles marked by their stability, the
/// continuum at a linear crossing as one dotted line; the legend in the top panel, where it
/// covers no data.
pub fn cycles<DB: DrawingBackend>(
    sweep: &[LoopCase],
    bounds: Option<(&[Branch], &[f64])>,
    scale: f64,
    gain: f64,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let x1 = sweep.last().map_or(1.0, |c| c.gain).max(gain * 1.05);
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let grey = RGBColor(90, 90, 90);
    let linear = bounds.map_or(&[][..], |(_, l)| l);
    let degenerate = at_linear_crossings(sweep, linear);
    let has = |s: Stability| {
        sweep.iter().enumerate().any(|(i, c)| {
            c.limit_cycles.cycles.iter().any(|l| {
                l.stability == s && !(degenerate.contains(&i) && s == Stability::Indeterminate)
            })
        })
    };
    let mut legend = Legend::new().columns(&[1, 2, 3]);
    if let Some((branches, linear)) = bounds {
        let stab = |s: Stability| {
            branches
                .iter()
                .any(|b| b.points.iter().any(|p| p.stability == s))
        };
        if !branches.is_empty() {
            legend.add(
                Key::Line(branch_stroke(grey, true)),
                "boundary branches, solid: stable",
            );
        }
        if stab(Stability::Unstable) {
            legend.add(Key::Line(branch_stroke(grey, false)), "dashed: unstable");
        }
        if !linear.is_empty() {
            legend.add(Key::Mark(linear_mark(BLACK)), "linear crossing");
        }
    }
    for (s, text) in [
        (Stability::Stable, "harmonic balance: stable"),
        (Stability::Unstable, "harmonic balance: unstable"),
        (Stability::Indeterminate, "indeterminate (Jacobian zero)"),
    ] {
        if has(s) {
            legend.add(Key::Mark(cycle_mark(s)), text);
        }
    }
    if !degenerate.is_empty() {
        legend.add(
            Key::Line(continuum_stroke()),
            "at a linear crossing: all amplitudes balance",
        );
    }
    legend.add(
        Key::Line(Stroke::dashed(VERTICAL_GREY, 1, 6, 4)),
        format!("the loop's gain {gain_name} = {}", sig(gain, 4)),
    );
    let none = Legend::new();
    const HEAD: [f64; 5] = [1.15, 1.35, 1.6, 1.9, 2.3];
    let t = panel!(&top, &legend, HEAD.len(), |a, i| {
        cycles_body(sweep, bounds, scale, (gain, gain_name), x1, 0, a, HEAD[i])
    });
    let b = panel!(&bottom, &none, 1, |a, _i| {
        cycles_body(sweep, bounds, scale, (gain, gain_name), x1, 1, a, 1.15)
    });
    Ok(Layout { panels: vec![t, b] })
}

// ---------------------------------------------------------------------------------------------
// The run and the exact orbit

/// The envelope of a run: over each window of one `period` from `t = 0`, the time of the
/// window's middle and the least and the largest `e` sampled in it; a last window its samples
/// span less than 80 % of is left out (its extremes would not be the cycle's). `period` must be
/// positive.
pub fn envelope(run: &[Sample], period: f64) -> Vec<(f64, f64, f64)> {
    // (window, first t, last t, least e, largest e)
    let mut windows: Vec<(i64, f64, f64, f64, f64)> = Vec::new();
    for &(t, e, _) in run {
        if !t.is_finite() || !e.is_finite() {
            continue;
        }
        let k = (t / period).floor() as i64;
        match windows.last_mut() {
            Some(w) if w.0 == k => {
                w.2 = t;
                w.3 = w.3.min(e);
                w.4 = w.4.max(e);
            }
            _ => windows.push((k, t, t, e, e)),
        }
    }
    if windows.last().is_some_and(|w| w.2 - w.1 < 0.8 * period) {
        windows.pop();
    }
    windows
        .into_iter()
        .map(|(k, _, _, lo, hi)| ((k as f64 + 0.5) * period, lo, hi))
        .collect()
}

/// Periods of the prediction shown in the window of the start of the run.
const WINDOW_PERIODS: f64 = 8.0;

/// The predicted period of a run, s.
fn predicted_period(c: &CycleRun) -> f64 {
    let w = c.predicted.1;
    if w.is_finite() && w > 0.0 {
        std::f64::consts::TAU / w
    } else {
        c.run.last().map_or(1.0, |p| p.0.max(1e-9))
    }
}

/// Data of the time-domain figure: the run, its last two periods, the exact orbit, and the
/// envelope of the run drawn over its whole length (`envelope_min`, `envelope_max`: the least and
/// largest `e` over each predicted period, at the period's middle).
pub fn sim_data(c: &CycleRun) -> Option<Table> {
    let mut rows = Vec::new();
    for (kind, pts) in [
        ("run", &c.run),
        ("run_tail", &c.run_tail),
        ("orbit", &c.orbit_samples),
    ] {
        for &(t, e, u) in pts {
            rows.push(vec![kind.to_string(), num(t), num(e), num(u)]);
        }
    }
    let env = envelope(&c.run, predicted_period(c));
    for (kind, pick) in [("envelope_min", 0usize), ("envelope_max", 1usize)] {
        for &(t, lo, hi) in &env {
            let e = if pick == 0 { lo } else { hi };
            rows.push(vec![kind.to_string(), num(t), num(e), String::new()]);
        }
    }
    Some(Table {
        header: vec!["kind", "t_s", "e", "u"],
        rows,
    })
}

const PREDICTED_RED: RGBColor = RGBColor(200, 30, 30);
const WINDOW_GREY: RGBColor = RGBColor(120, 120, 120);
const DF_GREY: RGBColor = RGBColor(120, 120, 120);

/// The styles of the time-domain figure: the predicted amplitude, the run, the envelope, the
/// window's edges, the DF sine, the run's last periods and the exact orbit.
struct SimStrokes {
    predicted: Stroke,
    run: Stroke,
    envelope: Stroke,
    window: Stroke,
    sine: Stroke,
    tail: Stroke,
    orbit: Stroke,
}

fn sim_strokes() -> SimStrokes {
    SimStrokes {
        predicted: Stroke::dashed(PREDICTED_RED, 2, 8, 5),
        run: Stroke::solid(color(0), LINE),
        envelope: Stroke::solid(color(0), LINE),
        window: Stroke::dashed(WINDOW_GREY, 1, 4, 3),
        sine: Stroke::dashed(DF_GREY, 2, 6, 5),
        tail: Stroke::solid(color(0), LINE + 2),
        orbit: Stroke::dashed(color(1), LINE, 8, 4),
    }
}

/// The window of the start of the run shown in the lower left panel: `[0, t]`, s.
fn window_end(c: &CycleRun) -> f64 {
    let t1 = c.run.last().map_or(1.0, |p| p.0).max(1e-9);
    (WINDOW_PERIODS * predicted_period(c)).min(t1)
}

/// The top panel: the envelope of the whole run, the predicted amplitude, the window's edge.
fn sim_envelope_body<DB: DrawingBackend>(
    c: &CycleRun,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let st = sim_strokes();
    let a_pred = c.predicted.0;
    let t1 = c.run.last().map_or(1.0, |p| p.0).max(1e-9);
    let env = envelope(&c.run, predicted_period(c));
    let emax = env
        .iter()
        .map(|p| p.1.abs().max(p.2.abs()))
        .filter(|v| v.is_finite())
        .fold(a_pred, f64::max)
        * head;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "The whole run from the {} prediction: envelope of e(t) over each period",
                if c.predicted_stable {
                    "stable"
                } else {
                    "unstable"
                }
            ),
            font(19),
        )
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, -emax..emax)?;
    standard_mesh(&mut chart, "time t  [s]", "e(t)")?;
    for s in [1.0, -1.0] {
        st.predicted
            .draw(&mut chart, vec![(0.0, s * a_pred), (t1, s * a_pred)])?;
    }
    st.envelope
        .draw(&mut chart, env.iter().map(|p| (p.0, p.2)).collect())?;
    st.envelope
        .draw(&mut chart, env.iter().map(|p| (p.0, p.1)).collect())?;
    let tw = window_end(c);
    st.window.draw(&mut chart, vec![(tw, -emax), (tw, emax)])?;
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The lower left panel: `e(t)` over the first periods of the run.
fn sim_window_body<DB: DrawingBackend>(
    c: &CycleRun,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let st = sim_strokes();
    let a_pred = c.predicted.0;
    let tw = window_end(c);
    let pts: Vec<(f64, f64)> = c
        .run
        .iter()
        .filter(|p| p.0 <= tw)
        .map(|p| (p.0, p.1))
        .collect();
    let emax = pts
        .iter()
        .map(|p| p.1.abs())
        .filter(|v| v.is_finite())
        .fold(a_pred, f64::max)
        * head;
    let mut chart = ChartBuilder::on(area)
        .caption("Its first periods", font(19))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..tw, -emax..emax)?;
    standard_mesh(&mut chart, "time t  [s]", "e(t)")?;
    for s in [1.0, -1.0] {
        st.predicted
            .draw(&mut chart, vec![(0.0, s * a_pred), (tw, s * a_pred)])?;
    }
    st.run.draw(&mut chart, pts)?;
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The lower right panel: the last two periods of the run, the exact orbit and the DF sine.
fn sim_tail_body<DB: DrawingBackend>(
    c: &CycleRun,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let st = sim_strokes();
    let (a_pred, w_pred) = c.predicted;
    let pts = c.run_tail.iter().chain(c.orbit_samples.iter());
    let tr = pts
        .clone()
        .map(|p| p.0)
        .fold(2.0 * std::f64::consts::TAU / w_pred, f64::max);
    let er = pts
        .map(|p| p.1.abs())
        .filter(|v| v.is_finite())
        .fold(a_pred, f64::max)
        * head;
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Its last two periods, the exact orbit, the DF sine",
            font(19),
        )
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..tr, -er..er)?;
    standard_mesh(&mut chart, "time from a maximum of e  [s]", "e")?;
    let n = 400;
    let sine: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = tr * i as f64 / n as f64;
            (t, a_pred * (w_pred * t).cos())
        })
        .collect();
    st.sine.draw(&mut chart, sine)?;
    st.tail
        .draw(&mut chart, c.run_tail.iter().map(|p| (p.0, p.1)).collect())?;
    if c.orbit.is_some() {
        st.orbit.draw(
            &mut chart,
            c.orbit_samples.iter().map(|p| (p.0, p.1)).collect(),
        )?;
    }
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The time-domain figure: on top the envelope of the whole run with the predicted amplitude;
/// below on the left its first periods (the window marked on top), on the right its last two
/// periods with the exact orbit and the describing function's sine; each legend where it
/// covers no curve.
pub fn sim<DB: DrawingBackend>(c: Option<&CycleRun>, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let Some(c) = c else {
        return Ok(Layout::default());
    };
    let (w, h) = root.dim_in_pixel();
    let (top, bottom) = root.split_vertically(h * 45 / 100);
    let (left, right) = bottom.split_horizontally(w * 44 / 100);
    let st = sim_strokes();
    let (a_pred, w_pred) = c.predicted;
    let mut env_legend = Legend::new().text_size(15).columns(&[1, 2, 3]);
    env_legend
        .add(
            Key::Line(st.envelope),
            "least and largest e(t) over each period",
        )
        .add(
            Key::Line(st.predicted),
            format!("predicted amplitude ±{}", sig(a_pred, 4)),
        )
        .add(Key::Line(st.window), "end of the window below");
    let mut window_legend = Legend::new().text_size(15);
    window_legend
        .add(Key::Line(st.run), "simulated e(t)")
        .add(Key::Line(st.predicted), "predicted amplitude");
    let mut tail_legend = Legend::new().text_size(15);
    tail_legend
        .add(
            Key::Line(st.sine),
            format!(
                "DF: {} cos({} t)",
                sig(a_pred, 4),
                tick(&((w_pred * 1e4).round() / 1e4))
            ),
        )
        .add(Key::Line(st.tail), "run, last two periods");
    if let Some(o) = &c.orbit {
        tail_legend.add(
            Key::Line(st.orbit),
            format!(
                "exact orbit A = {}, ω = {}: {}, |μ| = {}",
                sig(o.amplitude, 4),
                sig(o.w, 4),
                enum_name(o.stability),
                sig(o.spectral_radius, 3)
            ),
        );
    }
    const HEAD: [f64; 6] = [1.15, 1.3, 1.5, 1.75, 2.1, 2.6];
    let a = panel!(&top, &env_legend, HEAD.len(), |a, i| {
        sim_envelope_body(c, a, HEAD[i])
    });
    let b = panel!(&left, &window_legend, HEAD.len(), |a, i| {
        sim_window_body(c, a, HEAD[i])
    });
    let d = panel!(&right, &tail_legend, HEAD.len(), |a, i| {
        sim_tail_body(c, a, HEAD[i])
    });
    Ok(Layout {
        panels: vec![a, b, d],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_of_a_growing_sine_follows_its_amplitude() {
        // e = A(t) sin(w t) with A = 1 + t/10, sampled finely: the envelope over each period is
        // +-A at the period's middle to within the growth over half a period and the sampling.
        let w = 2.0;
        let period = std::f64::consts::TAU / w;
        let run: Vec<Sample> = (0..20_000)
            .map(|i| {
                let t = i as f64 * 0.005;
                (t, (1.0 + t / 10.0) * (w * t).sin(), 0.0)
            })
            .collect();
        let env = envelope(&run, period);
        // 31.83 periods: the last window holds 83 % of one and is kept.
        assert_eq!(env.len(), 32);
        for &(t, lo, hi) in &env[..env.len() - 1] {
            let a = 1.0 + t / 10.0;
            let tol = period / 20.0 + 1e-3;
            assert!(
                (hi - a).abs() < tol && (lo + a).abs() < tol,
                "{t}: {lo} {hi} {a}"
            );
        }
        assert!(envelope(&[], period).is_empty());
        // A last window with a tenth of a period of samples is left out.
        let short: Vec<Sample> = run.iter().copied().filter(|p| p.0 < 3.1 * period).collect();
        assert_eq!(envelope(&short, period).len(), 3);
    }

    #[test]
    fn the_continuum_at_a_linear_crossing_is_one_line_not_a_bar_of_points() {
        // The saturation loop's sweep has k = 6 on its linear crossing (k = 6 - 2e-15): there
        // harmonic balance returned 48 indeterminate cycles, drawn as a black bar.
        let r = &crate::figure_checks::loops()[0];
        let linear = &r.boundaries.as_ref().unwrap().linear_crossings;
        let at = at_linear_crossings(&r.sweep, linear);
        assert_eq!(at.len(), 1);
        let c = &r.sweep[at[0]];
        assert!((c.gain - 6.0).abs() < 1e-12, "{}", c.gain);
        // The continuum, and the loop's one stable cycle there.
        let n = |s: Stability| {
            c.limit_cycles
                .cycles
                .iter()
                .filter(|l| l.stability == s)
                .count()
        };
        assert!(n(Stability::Indeterminate) > 10);
        assert_eq!(n(Stability::Stable), 1);
        // No other gain of the sweep is taken for one.
        assert!(r
            .sweep
            .iter()
            .enumerate()
            .filter(|(i, _)| !at.contains(i))
            .all(|(_, c)| linear.iter().all(|k| (c.gain - k).abs() > 1e-6)));
    }

    #[test]
    fn cycle_marks_say_stable_filled_unstable_open_and_indeterminate_apart() {
        assert!(cycle_mark(Stability::Stable).filled);
        assert!(!cycle_mark(Stability::Unstable).filled);
        let ind = cycle_mark(Stability::Indeterminate);
        assert!(!ind.filled && ind.shape == Shape::Cross);
        assert_ne!(ind, cycle_mark(Stability::Unstable));
    }
}
