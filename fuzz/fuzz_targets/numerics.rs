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
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::ratelimit::RateLimiter;
use dfstab::statics::StaticNonlinearity;
use dfstab::labels::StaticKind;
use dfstab::tf::Tf;
use libfuzzer_sys::fuzz_target;

/// A finite number: mostly uniform in `[lo, hi]`, sometimes log-uniform over the whole double
/// range with either sign, sometimes any finite bit pattern, sometimes a special value.
fn num(u: &mut Unstructured, lo: f64, hi: f64) -> f64 {
    let sel: u8 = u.arbitrary().unwrap_or(0);
    let frac = |u: &mut Unstructured| u.arbitrary::<u32>().unwrap_or(0) as f64 / u32::MAX as f64;
    match sel % 16 {
        0 => {
            let v = f64::from_bits(u.arbitrary().unwrap_or(0));
            if v.is_finite() {
                v
            } else {
                lo
            }
        }
        1 => {
            let e = -300.0 + 600.0 * frac(u);
            let s = if u.arbitrary::<bool>().unwrap_or(false) {
                -1.0
            } else {
                1.0
            };
            s * 10f64.powf(e)
        }
        2 => [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-12,
            1e12,
            f64::MIN_POSITIVE,
            f64::MAX,
            lo,
            hi,
        ][u.arbitrary::<u8>().unwrap_or(0) as usize % 10],
        _ => lo + (hi - lo) * frac(u),
    }
}

/// `FUZZ_DEBUG=1` prints each input's parameters (to reproduce a timeout outside the fuzzer).
fn debug(what: impl FnOnce() -> String) {
    if std::env::var_os("FUZZ_DEBUG").is_some() {
        eprintln!("{}", what());
    }
}

fn no_nan(what: &str, v: f64) {
    assert!(!v.is_nan(), "NaN in an Ok result: {what}");
}

fn no_nan_opt(what: &str, v: Option<f64>) {
    if let Some(v) = v {
        no_nan(what, v);
    }
}

fn static_element(u: &mut Unstructured) -> StaticNonlinearity {
    let kind = match u.arbitrary::<u8>().unwrap_or(0) % 6 {
        0 => StaticKind::Saturation,
        1 => StaticKind::DeadZone,
        2 => StaticKind::Relay,
        3 => StaticKind::RelayHysteresis,
        4 => StaticKind::Backlash,
        _ => StaticKind::Sine,
    };
    let (slope, limit, level) = (num(u, 0.0, 10.0), num(u, 0.0, 2.0), num(u, 0.0, 10.0));
    StaticNonlinearity::from_kind(kind, slope, limit, level).unwrap_or(StaticNonlinearity::Sine)
}

fn element(u: &mut Unstructured) -> Option<Element> {
    match u.arbitrary::<u8>().unwrap_or(0) % 4 {
        0 | 1 => Some(Element::Static {
            element: static_element(u),
        }),
        2 => Some(Element::RateLimit {
            rate: num(u, 0.0, 10.0),
        }),
        _ => Element::engine(num(u, 0.0, 1.0), num(u, 0.0, 20.0), num(u, 0.0, 90.0)).ok(),
    }
}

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
        no_nan(&what, df.n_mag);
        no_nan(&what, df.n_phase_deg);
        no_nan(&what, df.inv_mag);
        no_nan(&what, df.inv_phase_deg);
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
