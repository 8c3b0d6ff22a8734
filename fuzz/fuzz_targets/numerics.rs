//! The numerical core with arbitrary finite parameters: the engine's describing function, the
//! static elements', the rate limiter's, harmonic balance of small random loops, and short
//! simulations of the paper's loop and of the general loop.
//!
//! Invariants: no panic, no hang beyond the library's caps (the target lowers the step and event
//! caps so that one input stays short; libFuzzer's `-timeout` catches the rest), and no NaN in a
//! result the library returns as `Ok`.
#![no_main]

use arbitrary::Unstructured;
use dfstab::feedback::Loop;
use dfstab::poly::Poly;
use dfstab::ratelimit::RateLimiter;
use dfstab::tf::Tf;
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;
use common::{debug, element, no_nan, no_nan_opt, num, static_element};

/// A small random transfer function: numerator degree 0-2, denominator degree 1-4.
fn small_tf(u: &mut Unstructured) -> Option<Tf> {
    let nd = u.arbitrary::<u8>().unwrap_or(0) as usize % 3;
    let dd = 1 + u.arbitrary::<u8>().unwrap_or(0) as usize % 4;
    let num_c: Vec<f64> = (0..=nd).map(|_| num(u, -10.0, 10.0)).collect();
    let mut den_c: Vec<f64> = (0..dd).map(|_| num(u, -10.0, 10.0)).collect();
    den_c.push(1.0);
    Tf::new(Poly::new(num_c), Poly::new(den_c)).ok()
}

fn check_engine_df(u: &mut Unstructured) {
    let (xi, om, sigma, beta) = (
        num(u, 0.0, 1.0),
        num(u, 0.0, 5.0),
        num(u, 0.0, 10.0),
        num(u, 0.0, 90.0),
    );
    debug(|| format!("engine df: {xi:e} {om:e} {sigma:e} {beta:e}"));
    if let Ok(df) = dfstab::describing::describing_function(xi, om, sigma, beta) {
        let what =
            format!("engine describing_function({xi:e}, {om:e}, {sigma:e}, {beta:e}) = {df:?}");
        no_nan(&what, df.value.n_mag());
        no_nan(&what, df.value.n_phase_deg());
        no_nan(&what, df.inv_mag());
        no_nan(&what, df.inv_phase_deg());
    }
}

fn check_static_df(u: &mut Unstructured) {
    let e = static_element(u);
    let a = num(u, 0.0, 10.0);
    if let Ok(n) = e.describing_function(a) {
        no_nan(&format!("{e:?} at A = {a}: re"), n.re);
        no_nan(&format!("{e:?} at A = {a}: im"), n.im);
    }
}

fn check_rate_limiter(u: &mut Unstructured) {
    let (rate, a, w) = (num(u, 0.0, 10.0), num(u, 0.0, 10.0), num(u, 0.0, 20.0));
    if let Ok(rl) = RateLimiter::new(rate) {
        if let Ok(n) = rl.describing_function(a, w) {
            no_nan(
                &format!("rate limiter {rate} at A = {a}, w = {w}: re"),
                n.re,
            );
            no_nan(
                &format!("rate limiter {rate} at A = {a}, w = {w}: im"),
                n.im,
            );
        }
    }
}

fn check_balance(u: &mut Unstructured) {
    let (Some(tf), Some(el)) = (small_tf(u), element(u)) else {
        return;
    };
    let k = num(u, -100.0, 100.0);
    let every = u.arbitrary::<bool>().unwrap_or(false);
    let Ok(lp) = Loop::siso(&tf, el, "k", k) else {
        return;
    };
    debug(|| format!("balance: {tf:?} {el:?} k = {k:e} every = {every}"));
    let mut bx = lp.search_box();
    // A coarse table keeps one input short; the search itself is unchanged.
    bx.n_sigma = 8 + u.arbitrary::<u8>().unwrap_or(0) as usize % 9;
    bx.n_w = 8 + u.arbitrary::<u8>().unwrap_or(0) as usize % 9;
    if let Ok(case) = lp.case(bx, every) {
        for c in &case.limit_cycles.cycles {
            let what = format!("limit cycle {c:?} of {tf:?} with {el:?} at k = {k}");
            no_nan(&what, c.sigma);
            no_nan(&what, c.w);
            no_nan(&what, c.beta0_deg);
            no_nan(&what, c.residual);
            no_nan(&what, c.jacobian_det);
            no_nan_opt(&what, c.harmonic_ratio);
        }
    }
}

fn check_paper_sim(u: &mut Unstructured) {
    use dfstab::simulate::{simulate, InitialState, SimConfig};
    let mut cfg = SimConfig::new(
        num(u, 0.0, 1.0),
        num(u, 0.0, 20.0),
        num(u, -50.0, 50.0),
        num(u, -100.0, 100.0),
    );
    cfg.beta_limit_deg = num(u, 0.0, 90.0);
    cfg.initial = InitialState {
        y_dot: num(u, -100.0, 100.0),
        theta_deg: num(u, -10.0, 10.0),
        theta_dot_deg_s: num(u, -10.0, 10.0),
        beta_deg: num(u, -90.0, 90.0),
        beta_dot_deg_s: num(u, -10.0, 10.0),
    };
    cfg.t_end = num(u, 0.0, 20.0);
    cfg.settings.max_steps = 200_000;
    debug(|| format!("simulate: {cfg:?}"));
    if let Ok(sim) = simulate(&cfg) {
        let r = &sim.result;
        let what = format!("simulate {cfg:?} -> {r:?}");
        for v in [
            r.sigma,
            r.sigma_peak,
            r.beta0_deg,
            r.w,
            r.period,
            r.mean_deg,
            r.stop_fraction,
            r.theta_amp_deg,
            r.steadiness,
            r.cycle_change,
            r.cycle_bias_deg,
        ] {
            no_nan_opt(&what, v);
        }
        no_nan(&what, r.t_final);
        for x in sim.final_state {
            no_nan(&what, x);
        }
    }
}

fn check_loop_sim(u: &mut Unstructured) {
    use dfstab::time::sim::{simulate, TimeSimSettings};
    let (Some(tf), Some(el)) = (small_tf(u), element(u)) else {
        return;
    };
    let k = num(u, -100.0, 100.0);
    let Ok(lp) = Loop::siso(&tf, el, "k", k) else {
        return;
    };
    let Ok(tl) = lp.time_loop() else {
        return;
    };
    let x0: Vec<f64> = (0..tl.state_len()).map(|_| num(u, -2.0, 2.0)).collect();
    let t_end = num(u, 0.0, 20.0);
    let settings = TimeSimSettings {
        max_steps: 200_000,
        max_events: 20_000,
        ..TimeSimSettings::default()
    };
    debug(|| format!("time::sim::simulate: {tf:?} {el:?} k = {k:e} x0 = {x0:?} t_end = {t_end:e}"));
    if let Ok(sim) = simulate(&tl, &x0, t_end, &settings) {
        let r = &sim.result;
        let what = format!("time::sim::simulate {tf:?} {el:?} k = {k} x0 = {x0:?} -> {r:?}");
        for v in [
            r.amplitude,
            r.peak,
            r.w,
            r.period,
            r.bias,
            r.output_amplitude,
            r.output_phase,
            r.events_per_period,
            r.cycle_change,
            r.steadiness,
        ] {
            no_nan_opt(&what, v);
        }
        no_nan(&what, r.t_final);
        for x in &sim.final_state {
            no_nan(&what, *x);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    match u.arbitrary::<u8>().unwrap_or(0) % 6 {
        0 => check_engine_df(&mut u),
        1 => check_static_df(&mut u),
        2 => check_rate_limiter(&mut u),
        3 => check_balance(&mut u),
        4 => check_paper_sim(&mut u),
        _ => check_loop_sim(&mut u),
    }
});
