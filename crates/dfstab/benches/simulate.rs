//! 300 s of the closed loop for the paper's worked example (`a0 = 20`, `a1 = 35`, `wn = 2`,
//! `xi = 0.4`) at relative tolerance 1e-10, with outcome detection and measurement: on the general
//! time domain (`Loop::lester(..).time_loop()`, what every command runs), and side by side on the
//! paper-only simulator it replaced, kept as the test oracle (`tests/common/paper_sim.rs`).
//!
//! # Measuring issue 21's ratio (general / replaced, at most 1.10)
//!
//! The two groups above run one after the other, so a load swing between them moves their ratio
//! by tens of percent (the records below). Two measures that the load does not move:
//!
//! - **Paired** (the group `paired general/replaced`): every iteration runs the general
//!   simulation and the replaced one back to back, alternating which runs first, each timed by
//!   the wall clock, and keeps the pairs whose two runs were never descheduled (the switch
//!   count of `/proc/thread-self/schedstat` unchanged), and the bench prints the median of their
//!   ratios with its quartiles: `cargo bench -p dfstab --bench simulate -- paired --warm-up-time 1
//!   --measurement-time 4` (the line `paired beta_l 90 deg: general/replaced median ...`).
//! - **Instructions** (callgrind): the bench binary's counting mode runs a few simulations of
//!   one simulator and no benchmark; count only them:
//!   `DFSTAB_SIM_ONLY=general DFSTAB_SIM_RUNS=7 DFSTAB_SIM_BETA=90 valgrind --tool=callgrind
//!   --toggle-collect='*counted*' target/release/deps/simulate-<hash>` (then
//!   `DFSTAB_SIM_ONLY=replaced`; `callgrind_annotate` for where they go; the binary is the one
//!   `cargo bench -p dfstab --bench simulate --no-run` names).
//!
//! Recorded medians, both groups in the same run (2 cores, load average about 10 from four other
//! builds; session 28): general 2.29 ms (`beta_l` 90) and 2.45 ms (45), replaced 1.95 ms and
//! 1.97 ms: the general path is 1.17x and 1.24x the replaced one, above issue 21's 10 %. An
//! earlier run at the same load gave 6.65/6.59 ms against 5.41/4.34 ms (1.23x, 1.52x); on the idle
//! machine (load average 1.8) 2.67/2.76 ms against 2.26/2.09 ms (1.18x, 1.32x). The likely
//! cost is the padding: the paper's 5 states run at capacity 8 ([`dfstab::time`]'s module docs).
//!
//! Session 4 (helper perf): the paper's loop at capacity 5 instead of 8 with the same bits (the
//! error norm averages over the norm capacity, not the array), its right-hand side inlined into
//! the stages, `e'` at a piece's start reused from the previous step's end, the per-piece samples
//! of `e` computed once for the window's and the cycles' ranges; every result bit-identical
//! (the test `capacity_leaves_every_bit_of_a_run`, the digest). The 8 vs 5 padding was not
//! where the time went (at capacity 5 alone the ratio hardly moved): the general loop's section
//! `e' = 0` needs `sin(beta)` at 4 samples of every step (the replaced simulator's `theta' = 0`
//! needs none) and its right-hand side is the generic one. Medians under load average 8.5-9.7
//! (three other helpers building; idle figures not available this stop): general 5.92/5.58 ms,
//! replaced 5.83/5.43 ms (1.02x, 1.03x) in one run, 5.50/5.16 against 5.44/5.60 ms (1.01x,
//! 0.92x) in the next; the groups run one after the other in alternation: general 5.99/5.06
//! against replaced 6.04/4.97 ms (0.99x, 1.02x), then 5.91/5.58 against 4.05/3.94 ms (a load
//! drop between the groups). Paired runs of 20 simulations alternating 20 times (a probe
//! outside the repository): median ratio 1.067x (`beta_l` 90) and 1.045x (45). Within 10 % in
//! every paired figure but the one spoilt by the load drop. On the idle machine after the merge
//! (load average 0.5-1.0, two runs): general 2.23/1.86 ms against replaced 1.97/1.74 ms (1.13x,
//! 1.07x), then 2.04/1.95 against 1.86/1.81 ms (1.10x, 1.08x): `beta_l` 45 is within 10 %,
//! `beta_l` 90 on the edge of it or just above.
//!
//! Session 5 (helper house4: one tolerance type, no change to the integration; every number
//! bit-identical, the plain report's `results.json` byte for byte). Main's bench binary and this
//! branch's alternated, 4 s measurements, load average 8-9 (four helpers building): general
//! 6.58/5.59 ms (main) against 6.46/5.19 ms (branch), then 5.76/5.88 against 6.14/6.15 ms; the
//! replaced simulator in the same runs 5.58/5.53, 5.22/4.08, 5.82/5.28, 5.04/4.38 ms. The branch
//! is main within the noise of this load; the general/replaced ratio (0.99-1.27x here) cannot be
//! told from 1.10x at this load, and was not worked on this stop.
//!
//! Session 6 (helper house5: dead public items, one Gauss-Legendre generator, one start-mode rule
//! for hysteresis and backlash; the integration and the measurement untouched, the plain report's
//! `results.json` byte for byte). Main's bench binary and this branch's alternated twice, 4 s
//! measurements, load average 7-8 (four helpers building): general 4.69/5.57 ms (main, `beta_l`
//! 90/45) against 4.45/5.34 ms (branch), then 5.80/5.08 against 5.23/5.29 ms; the replaced
//! simulator in the same runs 4.12/4.35, 5.33/5.00, 4.94/3.12, 5.08/4.44 ms. The branch is main
//! within the noise. Not worked on this stop: the general/replaced ratio (1.10-1.13x at `beta_l`
//! 90 on the idle machine) cannot be told at this load (0.83-1.63x within one run). Where the time
//! goes (perf, main's binary, `beta_l` 90): DOP853 steps 36 %, `sin` 17 % (the engine coupling at
//! 12 stages a step, and `sin(beta)` at the 3 interior samples of `e' = 0` per step in
//! `time::measure::section_crossings`), the measurement (`Track::e_dot`, `fundamentals`,
//! `range_with`, `Track::of`, `section_crossings`) 20 %, `sin_cos` 5 %, event location 2 %.
//!
//! Session 10 (helper perf8; load average 10-12 throughout, no quiet minute). The steps before
//! the analysis window keep only the projections the section search reads (`-C A x` and the
//! engine's `beta`; `Track::for_section`), bit for bit (the test
//! `the_section_before_the_window_is_bit_identical`; the plain report byte for byte). Main's
//! bench binary and this branch's alternated twice, 4 s measurements: general 8.81/5.94 ms
//! (main, `beta_l` 90/45) against 6.12/5.56 ms (branch), then 7.25/6.61 against 6.28/6.49 ms;
//! the replaced simulator in the same runs 6.21/5.17, 6.18/5.89, 5.47/5.17, 6.39/5.49 ms. At this
//! load the ratio to the replaced simulator (main 1.15-1.42x, branch 0.94-1.18x) cannot be told
//! from 1.10x. Tried and not kept: the fast `sin_engine` extended to `|beta| <= 3 pi/4` (fdlibm's
//! cosine kernel on the reduced quadrant, within one ulp of libm on 4 million points). It moves
//! 6904 numbers of the plain report's `results.json`, 94 of them by more than 1e-6, outside
//! issue 21's rule: the worst is checkpoint 147 (xi 0.4, a0 50, wn 5, the touch branch at a1
//! 71.98, a run that is not periodic next to a flip, multiplier -1.0029): `cycle_bias_deg` 7.81
//! -> 3.27, `bias_switches` 2 -> 0, `steadiness` 0.089 -> 0.026, `events` 235 -> 237; and the
//! exact gain-up margin of design 1 takes 26 orbits instead of 27. The 300 s runs of the
//! checkpoints amplify a one-ulp change of `sin` past any tolerance; only a bit-identical speed-up
//! of the simulation is open.
//!
//! Session 11 (helper sim9; load average 7-14 throughout, four other helpers building, no quiet
//! minute). The branch removes code written twice (the drivers' event loop, the chain's
//! period quadrature, the CLI's run set-up); the integration and the measurement are untouched
//! and every output is main's (the plain report's folder `diff -r` identical). Main's bench
//! binary and the branch's alternated, 1 s measurements, load average 8.6-8.9: general
//! `beta_l` 90 8.40/8.45/8.58 ms (main) against 8.33/8.15/8.47 ms (branch), the replaced
//! simulator 7.47/7.33/7.69 against 7.49/7.57/7.82 ms (1.12x, 1.15x, 1.12x main; 1.11x, 1.08x,
//! 1.08x branch); 3 s measurements at load 12-14, `beta_l` 90/45: general 16.97/18.12 and
//! 16.87/18.10 ms (main) against 17.75/17.84 and 19.49/19.22 ms (branch), replaced
//! 16.39/15.70, 16.55/18.18, 16.61/15.79, 17.46/16.13 ms: 1.00-1.19x either binary. Where the
//! time goes, counted (callgrind, 7 runs of `beta_l` 90 in each group of main's binary): the
//! general path 155.9 M instructions, 16 751 steps (7.4 k instructions a step), the replaced
//! simulator 152.4 M, 18 802 steps (6.1 k a step; its analysis alone 37.2 M against about 20 M
//! for the general one's): the general path takes 11 % fewer steps (`max_step_growth` 1.1) and
//! executes 2 % more instructions, so the 10 % left is in the cost of a step's instructions,
//! not in their number.
//!
//! Tried and not kept (session 11): deciding the sign of `e'` on a whole piece from rigorous
//! bounds (the enclosure of the dense output's projections `-C A x` and `beta`, and Taylor
//! bounds of `sin` on `[-pi/2, pi/2]`), so that the section search evaluates no sample of a
//! piece away from `e' = 0`: the same crossings bit for bit on 150 s at both stop angles, with a
//! disturbance's offsets and with the coupling `u = beta`, half the pieces decided, but 1 % fewer
//! instructions in all (`Track::e_dot` 5.06 M -> 2.58 M, the bounds +2.1 M), and its binary
//! measured 1.32x slower (11.1 against 8.4 ms, three alternations) with the integrator's
//! instruction count identical to the last instruction (66 683 561 in `Dop853::step_into`, its
//! share of the samples 36 % -> 51 %): a code or data layout effect on the integrator, the same
//! code run slower. At this machine's noise a change of the general path can move the ratio by
//! more than the 10 % it is held to without changing a computed number; a timing taken on one
//! build is not evidence of a speed-up.
//!
//! Before the unification (paper-only simulator, 2 shared cores, load average 4-5): `beta_l` 90 deg
//! 3.48 ms, 45 deg 3.34 ms; with the Runge-Kutta stages written out, 2.977 ms and 2.654 ms.
//!
//! At the merge (lead; idle, load average 1.4-1.8, two runs of 4 s measurements one minute
//! apart, the merged tree): general 3.30/2.94 ms (`beta_l` 90/45) against replaced 2.99 ms
//! (`beta_l` 90; 45 not captured) in the first, 1.10x; general 2.98/2.81 ms against replaced
//! 2.11/2.17 ms in the second, 1.41x/1.30x. The replaced simulator's own time moved by 40 %
//! between the runs with no change of code, the same layout or frequency effect sim9 saw: on
//! this machine the ratio is not measured to 10 %, and issue 21's figure stays open.
//!
//! Session 12 (helper sim10; load average 10-15 throughout, four other helpers building). The
//! measurement's work cut with every bit unchanged (the tests `capacity_leaves_every_bit_of_a_run`
//! and `the_section_before_the_window_is_bit_identical`, the digest, the plain report's folder
//! `diff -r` identical to main's binary): the engine's output inline at every quadrature node and
//! section sample, two components of a piece at one abscissa, the per-cycle means adding the
//! quadrature terms the harmonic pass computed, the attitude's extremes sampled with `e`'s.
//! Instructions (callgrind, 7 runs each, the counting mode above): general 155.52 M (main) ->
//! 149.99 M at `beta_l` 90 and 141.49 M -> 137.17 M at 45; the replaced simulator 151.80 M and
//! 144.08 M in main's build, 153.17 M and 146.06 M in this one (it shares the integrator, the
//! event search and the dense output, whose code layout moved): general/replaced 1.025 -> 0.979
//! at 90 and 0.982 -> 0.939 at 45 in the same binary. The exact orbit (`dfstab orbit --t-end 60
//! --format json`, `find_orbit` inclusive): 5.668 M -> 5.655 M at 45, 13.093 M -> 13.049 M at 90
//! (`cargo bench --bench orbit` at load 7-10: 3.77 / 8.49 / 4.39 ms, no main build to alternate
//! with this stop). Paired wall-clock medians with every pair kept were no measure at load 15
//! (single runs of 2.5 ms took 11-27 ms, quartiles 0.07x-15x), nor the scheduler's CPU time
//! (updated at ticks: a run often read 0), hence the filter on switches. Paired, this branch,
//! load average 4-8, three runs: general/replaced median 1.0445x (quartiles 1.018-1.067, 317
//! pairs kept), 1.0436x (354), 1.0285x (1.007-1.051, 1190) at `beta_l` 90; 1.0326x (409),
//! 1.0580x (12 pairs only), 1.0394x (1.013-1.063, 1106) at 45: within 5 % in all but the run of
//! 12 pairs, though the general run executes 2-6 % fewer instructions (its `sin` and `sin_cos`
//! calls and its larger pieces cost more cycles an instruction). Main's build was not measured
//! with this filter (no main bench binary with it this stop).
//!
//! The lead, idle (load 0.5-1.8) after the merge of session 12: the paired medians 1.0644x
//! (`beta_l` 90, quartiles 1.036-1.101) and 1.0770x (45, 1.050-1.108), ~1900 pairs each, then
//! 1.0615x and 1.0947x a minute later (within the 10 % in every paired run; the 45 figure above
//! the 1.05 aim); the plain groups in the same run general 3.06 / 3.15 ms against replaced
//! 3.00 / 2.58 ms. Before sim10's change (main b9b165a5, the plain groups, load 1.0): general
//! 2.22 / 2.10 ms against replaced 2.38 / 2.34 ms.
// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

/// The test oracle's folder (an inline module, so that `paper_sim`'s own files resolve under it).
#[path = "../tests/common"]
#[allow(dead_code, unused_imports)]
mod oracle {
    pub mod paper_sim;
}
use oracle::paper_sim;

use std::time::{Duration, Instant};

use criterion::{black_box, criterion_group, Criterion};
use dfstab::feedback::Loop;
use dfstab::time::input::InitialState;
use dfstab::time::sim::{simulate as simulate_loop, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;

/// The stop angles of every group, degrees.
const STOP_ANGLES: [f64; 2] = [90.0, 45.0];

/// The 300 s run of the worked example at stop angle `bl` on both simulators: the general time
/// domain's loop and start, and the replaced simulator's configuration.
struct Pair {
    tl: TimeLoop,
    x0: Vec<f64>,
    settings: TimeSimSettings,
    cfg: paper_sim::SimConfig,
}

impl Pair {
    fn new(bl: f64) -> Self {
        let tl = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, bl)
            .unwrap()
            .time_loop()
            .unwrap();
        let x0 = InitialState {
            theta_deg: 5.0,
            ..Default::default()
        }
        .to_state(&tl)
        .unwrap();
        let mut cfg = paper_sim::SimConfig::new(0.4, 2.0, 20.0, 35.0);
        cfg.beta_limit_deg = bl;
        cfg.initial.theta_deg = 5.0;
        Pair {
            tl,
            x0,
            settings: TimeSimSettings::default(),
            cfg,
        }
    }

    /// One run on the general time domain.
    #[inline(never)]
    fn general(&self) {
        black_box(
            simulate_loop(black_box(&self.tl), &self.x0, 300.0, &self.settings)
                .expect("simulation"),
        );
    }

    /// One run on the replaced paper-only simulator.
    #[inline(never)]
    fn replaced(&self) {
        black_box(paper_sim::simulate(black_box(&self.cfg)).expect("simulation"));
    }
}

/// How many times this thread has been switched onto a CPU (the third field of Linux's
/// `/proc/thread-self/schedstat`); `None` where the file cannot be read.
fn switches() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().nth(2)?.parse().ok()
}

/// How long `f` takes (wall clock), and whether it ran without being descheduled (the
/// thread's switch count unchanged; always `true` where it cannot be read). The scheduler's
/// own CPU time (the first field of the same file) is not used: it is updated only at ticks and
/// switches, so a run of a few milliseconds often reads as 0.
fn timed(f: impl FnOnce()) -> (Duration, bool) {
    let (n, t) = (switches(), Instant::now());
    f();
    let d = t.elapsed();
    (d, n == switches())
}

/// One group of the 300 s runs at both stop angles, each run by `run`.
fn runs_of(c: &mut Criterion, name: &str, run: fn(&Pair)) {
    let mut group = c.benchmark_group(name);
    for bl in STOP_ANGLES {
        let p = Pair::new(bl);
        group.bench_function(format!("beta_l {bl} deg"), |b| b.iter(|| run(&p)));
    }
    group.finish();
}

fn worked_example(c: &mut Criterion) {
    runs_of(c, "simulate 300 s a0 20 a1 35", Pair::general);
}

/// The same runs on the paper-only simulator the general time domain replaced, kept as the test
/// oracle (`tests/common/paper_sim.rs`): the side-by-side measure of issue 21's "no more than
/// 10 % slower", in the same minutes and the same binary.
fn replaced_simulator(c: &mut Criterion) {
    runs_of(
        c,
        "simulate 300 s a0 20 a1 35 (replaced paper simulator)",
        Pair::replaced,
    );
}

/// The load-proof ratio: every iteration runs the general simulation and the replaced one back
/// to back (in alternating order, so neither always runs first), and the ratio of the two times
/// is kept for the pairs whose two runs were never descheduled ([`timed`]: the time a run
/// waits while other processes run is then in neither). Criterion's figure is the general
/// run's time within the pairs; the line printed after the group is the median of the kept
/// pairs' ratios general/replaced, with its quartiles and how many pairs were left out.
fn paired(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate 300 s a0 20 a1 35 (paired general/replaced)");
    for bl in STOP_ANGLES {
        let p = Pair::new(bl);
        let mut ratios: Vec<f64> = Vec::new();
        let mut flip = false;
        let mut interrupted = 0usize;
        group.bench_function(format!("beta_l {bl} deg"), |b| {
            b.iter_custom(|iters| {
                let mut general = Duration::ZERO;
                for _ in 0..iters {
                    flip = !flip;
                    let ((g, gc), (r, rc)) = if flip {
                        let g = timed(|| p.general());
                        (g, timed(|| p.replaced()))
                    } else {
                        let r = timed(|| p.replaced());
                        (timed(|| p.general()), r)
                    };
                    general += g;
                    if gc && rc {
                        ratios.push(g.as_secs_f64() / r.as_secs_f64());
                    } else {
                        interrupted += 1;
                    }
                }
                general
            })
        });
        if !ratios.is_empty() {
            ratios.sort_by(f64::total_cmp);
            let q = |f: f64| ratios[((ratios.len() - 1) as f64 * f).round() as usize];
            println!(
                "paired beta_l {bl} deg: general/replaced median {:.4}x (quartiles {:.4}x-{:.4}x, \
                 {} pairs run without a switch, {interrupted} left out)",
                q(0.5),
                q(0.25),
                q(0.75),
                ratios.len()
            );
        }
    }
    group.finish();
}

/// The counting mode for callgrind (see the header): `DFSTAB_SIM_ONLY=general` (or `replaced`)
/// runs `DFSTAB_SIM_RUNS` (default 7) simulations at `DFSTAB_SIM_BETA` (default 90) degrees in
/// [`counted`], and no benchmark.
fn count_mode() -> bool {
    let Ok(which) = std::env::var("DFSTAB_SIM_ONLY") else {
        return false;
    };
    let num = |k: &str, d: f64| std::env::var(k).ok().map_or(d, |v| v.parse().expect(k));
    let p = Pair::new(num("DFSTAB_SIM_BETA", 90.0));
    let runs = num("DFSTAB_SIM_RUNS", 7.0) as usize;
    counted(&p, which == "general", runs);
    true
}

/// The runs callgrind counts (`--toggle-collect='*counted*'`).
#[inline(never)]
fn counted(p: &Pair, general: bool, runs: usize) {
    for _ in 0..runs {
        if general {
            p.general();
        } else {
            p.replaced();
        }
    }
}

criterion_group!(benches, worked_example, replaced_simulator, paired);

fn main() {
    if count_mode() {
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
