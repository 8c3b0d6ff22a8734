//! # dfstab: describing-function stability of launch vehicles with stop-limited thrust vectoring
//!
//! `dfstab` implements, and goes beyond, H. C. Lester, *A describing-function analysis of the stability
//! of a launch vehicle with nonlinear thrust vectoring*, NASA TN D-3035 (1965). A guided tour, in the
//! order the paper builds its argument, follows this first example.
//!
//! # Start here: a loop
//!
//! Every analysis takes a [`feedback::Loop`]: a linear part affine in one gain and a nonlinear
//! element, closed with negative feedback. The paper's loop is one constructor of it; a loop file
//! ([`loopfile`]) or a transfer function ([`feedback::Loop::siso`]) gives any other, and the same
//! calls follow.
//!
//! ```
//! use dfstab::balance::SearchBox;
//! use dfstab::feedback::Loop;
//! use dfstab::time::measure::Outcome;
//! use dfstab::time::sim::{simulate, TimeSimSettings};
//! use dfstab::vehicle::Vehicle;
//!
//! // The worked example: a0 = 20, a1 = 35 s, the engine xi = 0.4, wn = 2 rad/s, stops at 45 deg.
//! let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0)?;
//! // Exact linear stability along the gain path (a1).
//! let lin = l.stable_gains()?;
//! assert_eq!(lin.gain, "a1");
//! // Harmonic balance at a1 = 35 s: one stable limit cycle (sigma 1.0713, w 2.1566 rad/s).
//! let case = l.case(SearchBox::default(), false)?;
//! let c = &case.limit_cycles.cycles[0];
//! assert!((c.sigma - 1.0713).abs() < 1e-3 && (c.w - 2.1566).abs() < 1e-3);
//! // The same loop in the time domain, started on the predicted cycle (amplitude of beta_c, rad).
//! let tl = l.time_loop()?;
//! let x0 = l.cycle_start(c.sigma * 45f64.to_radians(), c.w)?;
//! let run = simulate(&tl, &x0, 300.0, &TimeSimSettings::default())?;
//! // It settles on the limit cycle the describing function predicts, to 0.2 % in frequency.
//! assert_eq!(run.result.outcome, Outcome::LimitCycle);
//! assert!((run.result.w.unwrap() / c.w - 1.0).abs() < 2e-3);
//! # Ok::<(), dfstab::Error>(())
//! ```
//!
//! # The paper's argument
//!
//! 1. [`vehicle`]: the rigid vehicle in the pitch plane, eqs. (1)-(2), with the Appendix B coefficients
//!    as the default (`max-q`) vehicle; the plant `theta/gamma = A(s)/C(s)` of eqs. (20)-(21) is derived
//!    from the 2x2 Laplace matrix.
//! 2. [`poly`] and [`tf`]: real polynomials and rational transfer functions (evaluation at `s = jw`,
//!    roots, cancellation of common factors).
//! 3. [`linear`]: the linear loop (engine `wn^2/(s^2 + 2 xi wn s + wn^2)`, autopilot `a0 + a1 s`,
//!    eqs. (5), (6), (22), (24)), exact linear stability boundaries (figure 8), gain-phase data
//!    (figure 9), margins and root loci.
//! 4. [`statics`]: describing functions of static nonlinearities (saturation, dead zone, relays,
//!    backlash, `sin x`) in closed form after Gelb & Vander Velde (1968), with a quadrature oracle.
//! 5. [`actuator`]: the control engine with hard stops under `beta0 sin(w t)` (eqs. (3)-(4),
//!    Appendix A) in closed form: every periodic steady state (linear, touch, dwell, one-sided, ...)
//!    with its Floquet multiplier, from an exact event-to-event map; the bands where the paper's
//!    mode rule is incomplete (jump, symmetry breaking). [`roots`] holds the bracketed root finder.
//! 6. [`describing`]: the describing function of engine-with-stops plus `sin(beta)` (eqs. (7)-(17),
//!    figure 5), per branch, with the harmonic content of the output; [`quasistatic`] is its limit for
//!    commands slow against the engine (`Omega < 1e-4`), where the closed form's cost grows as
//!    `1/Omega`.
//!
//! 7. [`balance`]: harmonic balance, eqs. (25)-(28): every limit cycle `1 + N G = 0` of a loop on
//!    every describing-function branch, its stability (sign of the harmonic-balance Jacobian, the
//!    paper's rule of figure 6), the verdicts and map of figure 11, the overlay of figure 10 and the
//!    boundaries of figures 12-13 by pseudo-arclength continuation.
//!
//! 8. [`time::sim`]: the analog computer, a time simulation of the nonlinear closed loop (eqs.
//!    (1)-(6) with `gamma = sin(beta)` and the stops of eq. (4), every element's events located
//!    exactly on the DOP853 dense output of [`ode`]), with outcome detection (equilibrium, limit
//!    cycle, non-periodic oscillation, divergence), the measured fundamental (`sigma`, `w` of the
//!    engine command for engine loops), a start near a predicted cycle and a threshold bisection;
//!    [`verify`] checks predicted cycles against them. The paper's loop runs through it as every
//!    loop does.
//! 9. [`time::orbit`]: exact periodic orbits of the nonlinear closed loop (Newton on the Poincaré
//!    return map, with the exact monodromy) with their Floquet multipliers: how far the describing
//!    function is off, without it; the saddle cycle that separates two basins at a threshold.
//! 10. [`ratelimit`]: the ideal rate limiter, its describing function in closed form (it depends on
//!     `R/(A w)` only), waveform and harmonics, checked against event-exact integration.
//!
//! # Any loop
//!
//! 11. [`feedback`]: the loop every analysis takes, a linear part affine in one named gain (the gain
//!     path: `a1` for vehicles) with a nonlinearity ([`nonlinearity::Element`]: the engine with stops
//!     and `sin(beta)`, the static elements of [`statics`], the rate limiter); its small-signal
//!     linearisation for [`linear`]'s exact crossings, its describing function for [`balance`], its
//!     state-space realisation for [`time`]. The paper's loop is [`feedback::Loop::lester`].
//!     Every describing function gives one value type, [`labels::DfPoint`] (`N`, its branch
//!     label, whether it attracts); the tables wrap it with their coordinates.
//! 12. [`lti`]: transfer functions affine in the gain ([`lti::AffineTf`]) and state space
//!     ([`lti::StateSpace`]: realisation, transfer function, poles, series connection).
//! 13. [`plant`]: the launch vehicle beyond the rigid body: bending modes seen by the gyros, slosh
//!     (spring-mass), autopilot filters; the linear part and a physical state-space realisation.
//! 14. [`loopfile`]: loop files (TOML) for a general SISO loop or a vehicle, with errors that name
//!     the key and line.
//! 15. [`time`]: the general loop in the time domain: every element's modes, events and resets, the
//!     simulation with outcome detection, exact periodic orbits with their exact monodromy
//!     ([`time::monodromy`]), their continuation in the gain with bifurcations and period doubling
//!     ([`time::continuation`]), and what a long motion settles on ([`time::attractor`]: Lyapunov
//!     exponent, return map, residences, amplitude band).
//!
//! # Real vehicles and trade studies
//!
//! 16. [`physical`]: the eight coefficients from physical data (mass, inertia, speed, density,
//!     thrust, drag, c.g. and gimbal stations, and the body's slender-body cross-section `S(x)`).
//! 17. [`study`]: flight conditions along a trajectory, dispersions (Monte Carlo with a fixed seed,
//!     or corners), a gain grid and the analyses of every case, each reproducible from its index;
//!     deterministic shards for clusters (`dfstab study`, `dfstab merge`).
//!
//! [`paper`] is the reproduction driver behind `dfstab report`: every figure's data and the
//! comparison with the numbers the paper states.
//! [`loop_report`] is its counterpart for any loop (`dfstab report --loop FILE`): linear stability
//! and root locus in the gain, `L(jw)` with the `-1/N` loci, the describing function, the limit
//! cycles and boundaries against the gain, and the time-domain checks with the exact orbits.
//!
//! # Units
//!
//! Time in seconds, frequencies in rad/s, angles in radians inside the library unless a name ends in
//! `_deg`. Lengths follow the paper (inches), so `control_force` is in in/s^2 per unit `sin(beta)`.
//!
//! # References
//!
//! H. C. Lester, "A describing-function analysis of the stability of a launch vehicle with nonlinear
//! thrust vectoring", NASA Technical Note D-3035, Langley Research Center, 1965.

pub mod actuator;
pub(crate) mod arclength;
pub mod balance;
pub mod cancel;
pub mod delay;
pub mod describing;
pub mod error;
pub mod feedback;
#[doc = include_str!("hazards.md")]
pub mod hazards {}
pub mod hybrid;
pub mod initial_history;
pub mod labels;
pub mod limits;
pub mod linear;
pub mod loop_report;
pub mod loopfile;
pub mod lti;
pub mod margins;
pub mod nonlinearity;
pub mod ode;
pub mod paper;
pub mod physical;
pub mod plant;
pub mod poly;
pub mod quadrature;
pub mod quasistatic;
pub mod ratelimit;
pub mod ring;
pub mod roots;
pub mod statics;
pub mod study;
pub mod tf;
pub mod time;
pub mod vehicle;
pub mod verify;

pub use error::{Error, Result};
