//! Criterion benchmark of the paper's reproduction driver [`dfstab::paper::compute`]: every
//! analysis of `dfstab report` (figures 4-13, the worked case, the simulation checkpoints with
//! their exact orbits and the comparison with the paper), without drawing or writing files.
//! Target (issue 10): `dfstab report` under 3 s wall on the 2-core machine, aim 1.5 s.
//!
//! Recorded median (quiet machine, load average 1.8 from the bench itself): 2.971 s (10 samples,
//! estimate 2.887-3.048 s): the driver alone is at the 3 s target, so `dfstab report` (3.46 s
//! wall, 6.3 s CPU, with the figures and files) is not under it. Where the time goes (`dfstab
//! report --timings`, the analyses run in parallel on the 2 cores): figure 8, 4, 9, 10, the
//! Nichols chart and the root locus finish within 0.1 s; figures 12-13 (the describing-function
//! boundaries, 40 curves) at 0.75 s; figure 5 at 0.90 s; figure 11 at 1.05 s; the simulation
//! checkpoints (249 runs from predicted cycles, basin bisections, saddles and the
//! finite-difference Floquet multipliers of [`dfstab::orbit`]) end at 3.30 s and are the critical
//! path; the 40 figures are drawn in 0.06 s and the files written in 0.09 s after that.
//!
//! Session 7 (the staged saddle search of session 6; this machine's speed varied by a third from
//! one minute to the next, so only figures taken back to back compare): **2.300 s** (10 samples,
//! estimate 2.192-2.423 s) in a fast spell; 2.848 s and 3.414 s in two slower ones the same
//! morning. `dfstab report` itself (`/usr/bin/time`, nine runs in a row): 2.50-2.89 s wall, median
//! 2.66 s (4.8-5.6 s CPU), and 2.31-2.69 s in five more: under the 3 s target. Where the time goes
//! (`--timings`): figures 12-13 done at 0.92 s, figure 5 at 1.07 s, figure 11 at 1.24 s, the
//! simulation checkpoints at 2.63 s (still the critical path), the figures drawn by 2.77 s, the
//! files at 2.90 s. By CPU (perf): the checkpoints 48 % (their threshold bisections 22 %, the
//! saddles' and orbits' Newton with finite-difference Jacobians 12 %), the describing-function
//! boundaries 16 %, figure 5 12 %, drawing 4 % (PNG deflate at level 1 now); `sin` of the engine
//! coupling alone is 15 %. The 1.5 s aim needs about a third less CPU: the checkpoints' orbits on
//! the exact monodromy (their multipliers would move by about 1e-4, so the digest is re-blessed)
//! and fewer bisection runs.
//!
//! Session 4 (helper perf; no idle machine this stop, load average 7-11 from three other
//! helpers' builds): `dfstab report` 13.2-15.5 s wall, 4.5-5.6 s of CPU in four runs after the
//! simulator's bit-identical speed-ups (5.9 s of CPU in one run before them): the wall time under
//! this load says nothing about the idle 2.5 s target, which is not shown met. By CPU (perf, one
//! run before the speed-ups): DOP853 steps with the engine's right-hand side and `sin` 34 %, the
//! exact monodromy (5 x 5 products, Padé exponentials of the Magnus steps) 15 %, the measurement
//! of runs (projections, section, ranges, quadratures) 7 % (and part of the 10 % in `sin_cos`
//! and `cos`), the closed-form engine's contact search 4 %; drawing and writing about 2 %.
//!
//! Session 5 (helper house4; load average 7-9 throughout, no idle minute): `dfstab report`
//! (`/usr/bin/time`, main's binary and this branch's alternated three times): main 13.33, 13.38,
//! 14.34 s wall (5.85-6.36 s CPU), branch 12.97, 14.89, 14.50 s (5.63-6.39 s CPU), the same
//! `results.json` byte for byte. Which section costs what, by CPU (one thread,
//! `RAYON_NUM_THREADS=1 dfstab report --timings`, main's binary, 5.4 s CPU under that load): the
//! simulation checkpoints 4.96 s of 9.0 s of analyses (55 %), figure 5 1.49 s (17 %), the
//! margins section 1.23 s (14 %), figures 12-13 1.02 s (11 %), figure 11 0.16 s, the rest
//! (figures 4, 8, 9, 10, the Nichols chart, the root locus, the worked example) 0.13 s; the 40
//! figures 0.6 s and the files 0.1 s after. By symbol (perf, 2 threads): DOP853 steps 14 %,
//! `sin` 12 %, `sin_cos`/`cos` 10 %, the exact monodromy's 5 x 5 products, solves and axpys 12 %,
//! the measurement of runs (`e'`, projections, ranges, fundamentals, section) 8 %, the delayed
//! loops' input history (`InputHistory::eval`) 2.3 %. The 1.5 s aim is not met;
//! what would reach it is in the checkpoints (fewer bisection runs of their unstable points, 200
//! s each, up to 12), which moves the digest's checkpoint values: not taken this stop.
//!
//! Session 6 (helper house5; load average 9.1-9.7 throughout, no idle minute): `dfstab report`
//! (`/usr/bin/time`, main's binary and this branch's alternated three times): main 11.03, 13.12,
//! 11.27 s wall (6.0-6.3 s CPU), branch 12.89, 12.90, 11.65 s (5.6-6.4 s CPU), `results.json`
//! byte for byte. `--timings` under that load: figures 12-13 done at 2.6 s, figure 5 at 3.5 s,
//! figure 11 at 4.1 s, the margins at 8.0 s, the simulation checkpoints at 11.9 s (still the
//! critical path; they start when figures 12-13 end, and every independent section already runs
//! in `rayon::join`). The 1.5 s aim and the idle 2.5 s check were not reached or re-measured this
//! stop: the lever is still the checkpoints' runs (in `verify`, which this helper does not own).
//!
//! Session 8 (helper house6; load average 7-10 throughout, no idle minute). Two changes, every
//! number of `results.json` and every CSV byte for byte: the exact return map computes its
//! monodromy only when a Newton step asks for it (the line search's rejected trials, up to 8 per
//! iteration of a failing saddle search, no longer pay for the Magnus steps and products; a
//! check pass keeps their errors where they were raised), and the delayed input history looks
//! for its piece from the last one used. `dfstab report` (`/usr/bin/time`, main's binary and
//! this branch's alternated three times): main 15.71, 17.07, 15.97 s wall (6.96, 7.56, 7.15 s
//! CPU), branch 14.37, 13.89, 13.18 s (6.22, 6.05, 5.83 s CPU); four more pairs at load 5-7: mean
//! 6.49 s CPU (main) against 5.45 s (branch): 16 % less CPU in both sets. One thread
//! (`RAYON_NUM_THREADS=1 --timings`, same load): the simulation checkpoints 7.9 -> 5.8 s, the
//! margins section (with the worked example's check) 4.1 -> 3.1 s, figure 5 1.8 s and figures
//! 12-13 1.5 s unchanged; in all 15.7 -> 13.8 s. Scaled to the idle machine's last figure
//! (main 3.0 s wall, 5.7-6.1 s CPU) that is about 2.5 s wall: on the line, not clearly
//! under it, and not measured idle. By CPU (perf, one thread): the checkpoints 40 % (threshold
//! runs 18 %, the saddles' Newton 10 %, was 19 %), the margins 25 % (the exact ones' delayed
//! orbits with finite-difference Jacobians 12 %), figure 5's enumeration of every steady state
//! 13 %, figures 12-13 10 %, drawing 7 %.
//!
//! Session 9 (helper perf7; load average 8.1-8.3 throughout). The actuator's enumeration of
//! every steady state (figure 5, `all_branches` at each of 1896 points; `describing_function`
//! there takes 2.7 ms in all, it never reaches its full-enumeration fallback on these grids)
//! followed each touch chain to 48 contacts or the end of its window, while the targets read at
//! most 4 (the scan) or `k` (one target's root search and state): now it stops there, the same
//! contacts bit for bit. `figure5_paper` on one thread 1.52 -> 1.08 s. `dfstab report`
//! (`/usr/bin/time`, main's binary and this branch's alternated three times): main 15.89, 15.45,
//! 15.58 s wall (7.69, 7.47, 7.37 s CPU), branch 14.07, 13.69, 13.50 s (6.74, 6.56, 6.58 s CPU):
//! 11 % less CPU than main; every file of the report byte for byte the same as main's. The
//! idle 2.5 s check is still not measured (no idle minute).
//!
//! Session 10 (helper perf8; load average 10-14 throughout, no quiet minute). Three changes, every
//! file of the plain report byte for byte the same as main's (`diff -rq`): the closed-form
//! engine's contact search (figure 5 and every steady state of the describing functions) advances
//! its uniform samples by rotating the phases instead of calling `exp`, `sin` and `cos` at each,
//! and evaluates directly only where a rotated sample is within a margin of a sign change (the
//! test `rotated_scan_finds_the_sampled_contacts_bit_for_bit` holds it to the direct scan); the
//! simulation's steps before the analysis window keep only the section's projections; and the
//! boundaries of figures 12-13 with the checkpoints after them, the longest chain, start first.
//! One thread (perf): `Dyn::next_contact` 19.4 % -> 16.8 % of the samples (its Brent refinements
//! are now half of it). `dfstab report` (`/usr/bin/time`, main's binary and this branch's
//! alternated three times, load 12.0-13.6): main 15.48, 15.06, 15.91 s wall (5.53, 5.49, 5.89 s
//! CPU), branch 14.01, 15.36, 15.70 s (5.14, 5.42, 5.73 s CPU); two more pairs at load 8.2: main
//! 14.94, 11.84 s (6.25, 5.57 s CPU), branch 11.10, 11.51 s (5.23, 5.39 s CPU): 4-8 % less CPU. The idle
//! 2.5 s check is not measured (no quiet minute). Leads: the contact scan's samples where the
//! velocity changes sign far from both stops (a bound `h^2/8 max|x''|` on the chord would clear
//! most of them without a direct evaluation); the checkpoints' threshold runs.
//!
//! Session 11 (helper perf9; load average 8-14 throughout from the other helpers' builds, no
//! quiet minute). Where the time went (main, one thread, `--timings` and perf, load 1.4-2 at the
//! start of the stop): the analyses 4.66 s of CPU (checkpoints 2.09 s, the margins section with
//! the worked example's check 1.28 s, figure 5 0.72 s, figures 12-13 0.46 s), the figures 0.34 s,
//! the files 0.33 s. The files were nearly all waiting: 78 `fsync`s one after the other (0.2-0.37
//! s of wall; `to_json` and the page are 13 ms of CPU). Per-thread scheduler statistics
//! (`/proc/PID/task/*/schedstat`: run, run-queue wait, the rest asleep) showed the two rayon
//! threads asleep 0.29 s in all, nearly all of it in the files phase: the analyses keep both
//! cores busy, so their CPU is what sets the wall time. Three changes, every file of the plain
//! report byte for byte main's (`diff -r`, six pairs of runs): the files written many at once
//! (`StagedDir::write_all`, up to 16 threads; the 78 syncs 0.37 s in a row, about 0.03 s
//! concurrently on this disk); figure 5's 72 points per damping ratio that lie on lines of both
//! families computed once (7.6 % of its `all_branches` calls); the describing-function margins'
//! golden-section searches looking for their own kind of crossover only and sharing the `sigma`
//! they meet (`df_margins` 516.8 M -> 434.0 M instructions, callgrind, for the design `xi 0.4,
//! a0 20, wn 3`). Under this load neither wall nor CPU time separates main and branch (one
//! thread: main 6.06, 5.80 s CPU, branch 5.76, 5.60 s; two threads: main 5.44, 5.35, 5.63 s,
//! branch 5.47, 5.70, 5.32 s, wall 28-42 s both); expected idle: about 0.1 s less in the files
//! phase and 0.1 s less CPU (0.05 s of wall). The idle 2.5 s check is not measured, and the
//! change is not enough to promise it: the CPU is in the simulations (DOP853 steps with the
//! engine's `sin` 30 %) of the checkpoints' threshold bisections and saddles and of the margins'
//! runs and delayed orbits.
//!
//! At the merge (lead): helper ring3 rewrote `margins/describing.rs` for chains and rings in the
//! same stop, with each golden-section search looking for its own kind of crossover and the
//! three searches run in parallel; that version landed and perf9's shared-`sigma` memo did not
//! (the searches now run at once, so there is little to share). Idle after the merge (load
//! average 1.8), main's binary and the merged one alternated, 3 runs each: main 3.26, 2.67,
//! 2.80 s wall (6.16, 5.13, 5.42 s CPU), merged 2.68, 2.71, 2.66 s (5.26, 5.31, 5.17 s CPU);
//! `results.json` and every other file byte-identical. Still above 2.5 s.
//!
//! Session 12 (helper perf10; load average 11-15 throughout from five helpers' builds, no quiet
//! minute). One change, every file of the plain report byte for byte main's (`diff -r`): the
//! exact margins' delayed continuation records a point on `eval`'s return of the fine map
//! instead of running it again (callgrind, one thread: `dfstab margins --exact --xi 0.4 --a0 20
//! --wn 3 --a1 20` 1,680.2 M -> 1,675.1 M instructions, -0.3 %). `dfstab report`
//! (`/usr/bin/time`, main's binary and this branch's alternated five times, load 12.2-15.2):
//! main median 26.62 s wall, 6.67 s CPU (5.65-7.41), branch 25.30 s wall, 6.24 s CPU
//! (6.07-7.45): the difference is the load's noise, not the change (about 0.1 % of the report).
//! Not reached: the 2.5 s target idle and the 4 s CPU aim. Where the CPU is (perf, one thread,
//! main, load 1.4 at the start of the stop, 6.3 s sampled): the checkpoints' `verify_one` 49 %
//! (threshold bisection runs 19 %, saddle searches 12 %, the stable points' runs and orbits the
//! rest), figure 5 12 % (`all_branches`: the contact scans), figures 12-13 10 %, the margins
//! section 17 % (time margins 6 %, the exact margins' delayed finite-difference Jacobians 7.5 %,
//! describing-function margins 3 %). Tried and dropped: ending a bisection run early once a
//! Lyapunov function of the loop between its stops certifies that it settles (sound, and the
//! report byte for byte the same), but it almost never fires: a run counts as settled either
//! when `e` over the window (100-200 s) is within 1e-6 of the stop, which needs a decay by 1e-8
//! before 100 s that a certificate with half the slowest rate of the linearised loop rarely
//! shows, or by the falling per-cycle amplitudes of a slow decay near the linear boundary, which
//! no such bound decides; `dfstab verify --a0 10,20 --wn 2,5` took 4,952.8 M instructions
//! against main's 4,917.2 M. What is left needs a change of method (and a re-blessed digest):
//! the thresholds' saddle stages (30 of 72 thresholds run 19-21 more bisection runs to 1e-8,
//! 582 of the 1328 bisection runs, and 26 of them still find no saddle), and the delayed
//! Jacobian reused between corrector iterations.

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::paper::{compute, Parameters};
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let v = Vehicle::max_q();
    let par = Parameters::paper(90.0);
    let mut g = c.benchmark_group("report");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(1));
    g.measurement_time(Duration::from_secs(30));
    g.bench_function("paper::compute (every analysis of dfstab report)", |b| {
        b.iter(|| {
            let r = compute(&v, &par, &|_| {}).unwrap();
            assert!(!r.checks.is_empty());
            r
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
