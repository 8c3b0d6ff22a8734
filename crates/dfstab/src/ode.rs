//! Explicit adaptive Runge–Kutta integration with dense output and event location.
//!
//! # Method
//!
//! [`Dop853`] is the Dormand–Prince 8(5,3) pair of Hairer, Nørsett and Wanner (the `DOP853` code):
//! a 12-stage explicit method of order 8 whose local error is estimated by a blend of an embedded
//! 5th-order and 3rd-order solution, with the first-same-as-last stage reused, and a continuous
//! extension of order 7 that costs three more stages per step. It is the right tool for the smooth,
//! non-stiff problems of this crate at tight tolerances (`rtol` 1e-10 to 1e-12), where it needs several
//! times fewer derivative evaluations than a 5th-order pair.
//!
//! The state is a fixed-size array `[f64; N]` (const generic); a step allocates nothing. The
//! integrator advances forward in time only. Every accepted step is returned as a [`DenseStep`], a
//! self-contained interpolant valid on that step, so that drivers can locate events on it, sample it
//! and take quadratures over it (see [`crate::hybrid`]).
//!
//! Step-size control (all in [`OdeSettings`]): the error of a step is measured in the weighted RMS norm
//! with weights `atol + rtol * max(|y_old|, |y_new|)`; a step is accepted when that norm is at most 1,
//! and the next step is scaled by `safety * err^(-1/8)` clamped to `[0.2, max_growth]` (10 by
//! default; no growth right after a rejection). The step never exceeds `h_max`; a step smaller than
//! `h_min` (or than ten units in the last place of `t`) is an error, and so is exceeding
//! `max_steps`. Non-finite trial states are treated as rejected steps.
//!
//! # Events
//!
//! [`locate_first_event`] looks for sign changes of event functions `g_i(t, y)` inside one step. Each
//! function is sampled at the step ends (with the exact step-end states) and at `samples - 1` interior
//! points of the dense output. A sign change between two samples is refined by Brent's bracketed root
//! finder on the dense output to a few units in the last place of `t` (no unguarded Newton); the
//! returned time lies on the far side of the crossing, so a driver restarting there sees the new
//! sign. A
//! direction filter ([`Direction`]) keeps only rising, only falling or both kinds of crossing, and the
//! earliest crossing of all functions wins (ties: the lowest index).
//!
//! Numerical hazards and how they are handled:
//!
//! - **Zero at the start of a step.** After an event the caller usually resets the state onto the
//!   event surface, so the function is exactly zero at the start of the next step. Such a start is not
//!   a crossing (it must not re-trigger at once), and the function's sign just after the start is taken
//!   from the dense output at a tiny interior probe (`h * 2^-20`), then at the regular samples, until a
//!   non-zero value is seen; a later genuine crossing inside the same step is still found. Only an exact
//!   zero gets this treatment, so drivers should reset states exactly onto the surface.
//! - **Grazing.** A function can dip through zero and come back between two samples (two close roots,
//!   tiny slope). When three consecutive samples of one sign show an interior minimum of `|g|` that is
//!   small compared with the variation between them (or a parabola through the last three samples puts
//!   the minimum inside an end sub-interval), a golden-section search for the minimum of `|g|` on the
//!   dense output looks for a value of the other sign; if one is found, the first root is bracketed and
//!   refined as above. A tangency that stays exactly on one side within rounding is not an event.
//! - **Zero at a sample.** A function that reaches exactly zero at an interior sample counts as a
//!   crossing at that sample in the direction it came from.
//!
//! The integrator is deterministic: the same inputs give bit-identical outputs (no threads, no clocks).
//!
//! # References
//!
//! E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I: Nonstiff Problems*,
//! 2nd ed., Springer 1993, section II.10 (the DOP853 coefficients and its dense output).
//! R. P. Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall 1973, ch. 4 (zeroin).

// Exact floating-point comparisons are intended here: an event function that is exactly zero at a
// step start (after an exact reset) is treated differently from a tiny non-zero value.
#![allow(clippy::float_cmp)]
// The method coefficients keep the digits they were published with.
#![allow(clippy::excessive_precision)]

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Step-size control and limits of the integrator, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdeSettings {
    /// Relative tolerance (per component, weighted RMS norm). Must be in `[1e-15, 1)`.
    pub rtol: f64,
    /// Absolute tolerance. Must be `>= 0`, and `rtol` or `atol` must be positive.
    pub atol: f64,
    /// First step size; `0` selects it automatically (Hairer's estimate).
    pub h_init: f64,
    /// Largest step size (`f64::INFINITY` for no limit).
    pub h_max: f64,
    /// Smallest step size; a step that would need to be smaller is an error.
    pub h_min: f64,
    /// Largest number of steps (accepted plus rejected) over the life of an integrator.
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in `(0, 1)`.
    pub safety: f64,
    /// Largest factor by which a step may exceed the last accepted one, `> 1` (default 10).
    #[serde(default = "default_max_growth")]
    pub max_growth: f64,
}

fn default_max_growth() -> f64 {
    10.0
}

impl Default for OdeSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            h_init: 0.0,
            h_max: f64::INFINITY,
            h_min: 0.0,
            max_steps: 1_000_000,
            safety: 0.9,
            max_growth: default_max_growth(),
        }
    }
}

impl OdeSettings {
    /// Checks every field; the error names the offending field.
    pub fn validate(&self) -> Result<()> {
        if !(self.rtol.is_finite() && self.rtol >= 1e-15 && self.rtol < 1.0) {
            return Err(Error::invalid("rtol", self.rtol, "must be in [1e-15, 1)"));
        }
        if !(self.atol.is_finite() && self.atol >= 0.0) {
            return Err(Error::invalid(
                "atol",
                self.atol,
                "must be a finite number >= 0",
            ));
        }
        if !(self.h_init.is_finite() && self.h_init >= 0.0) {
            return Err(Error::invalid(
                "h_init",
                self.h_init,
                "must be a finite number >= 0 (0 = automatic)",
            ));
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(Error::invalid(
                "h_max",
                self.h_max,
                "must be > 0 (may be infinite)",
            ));
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0 && self.h_min < self.h_max) {
            return Err(Error::invalid(
                "h_min",
                self.h_min,
                "must be finite, >= 0 and < h_max",
            ));
        }
        if self.max_steps == 0 {
            return Err(Error::invalid("max_steps", 0.0, "must be >= 1"));
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return Err(Error::invalid("safety", self.safety, "must be in (0, 1)"));
        }
        if !(self.max_growth.is_finite() && self.max_growth > 1.0) {
            return Err(Error::invalid(
                "max_growth",
                self.max_growth,
                "must be a finite number > 1",
            ));
        }
        Ok(())
    }
}

/// A right-hand side `y' = f(t, y)` for a state of `N` components.
///
/// Implemented for every closure `Fn(f64, &[f64; N]) -> [f64; N]`.
pub trait OdeSystem<const N: usize> {
    /// The derivative of the state at time `t`.
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N];

    /// [`OdeSystem::rhs`] written into `out` (what [`Dop853`] calls: a system that can fill its
    /// stage in place saves the copies of a returned array).
    #[inline]
    fn rhs_into(&self, t: f64, y: &[f64; N], out: &mut [f64; N]) {
        *out = self.rhs(t, y);
    }
}

impl<F, const N: usize> OdeSystem<N> for F
where
    F: Fn(f64, &[f64; N]) -> [f64; N],
{
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N] {
        self(t, y)
    }
}

/// Work counters of an integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OdeStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evals: usize,
}

/// The interpolant of one accepted step: the order-7 continuous extension of DOP853.
///
/// `eval(t0) == y0` exactly; `eval(t1)` agrees with `y1` to rounding. Valid on `[t0, t1]` (it can be
/// evaluated slightly outside, with growing error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// End of the step.
    pub t1: f64,
    /// State at `t0`.
    pub y0: [f64; N],
    /// State at `t1` (as computed by the step, not by the interpolant).
    pub y1: [f64; N],
    /// Interpolation coefficients (the `F` rows of the DOP853 dense output).
    pub(crate) coef: [[f64; N]; 7],
}

impl<const N: usize> DenseStep<N> {
    /// An empty step (all zeros) for [`Dop853::step_into`] to fill.
    pub(crate) fn zeroed() -> Self {
        DenseStep {
            t0: 0.0,
            t1: 0.0,
            y0: [0.0; N],
            y1: [0.0; N],
            coef: [[0.0; N]; 7],
        }
    }

    /// Step length `t1 - t0`.
    pub fn h(&self) -> f64 {
        self.t1 - self.t0
    }

    /// The interpolated state at `t`.
    pub fn eval(&self, t: f64) -> [f64; N] {
        let h = self.t1 - self.t0;
        let x = (t - self.t0) / h;
        let x1 = 1.0 - x;
        let mut y = [0.0; N];
        for i in 0..N {
            let c = &self.coef;
            let mut v = c[6][i] * x;
            v = (v + c[5][i]) * x1;
            v = (v + c[4][i]) * x;
            v = (v + c[3][i]) * x1;
            v = (v + c[2][i]) * x;
            v = (v + c[1][i]) * x1;
            v = (v + c[0][i]) * x;
            y[i] = self.y0[i] + v;
        }
        y
    }

    /// A rigorous enclosure `(lo, hi)` of component `i` of the interpolant over the step (and of the
    /// step-end state `y1`), up to rounding: with `x` and `1 - x` in `[0, 1]` the nested form is
    /// bounded by the sum of the coefficients' magnitudes. Cheap; used to skip event searches on
    /// steps that cannot reach an event surface.
    pub fn component_range(&self, i: usize) -> (f64, f64) {
        let r: f64 = self.coef.iter().map(|c| c[i].abs()).sum();
        let r = r * (1.0 + 8.0 * f64::EPSILON);
        let y0 = self.y0[i];
        let (lo, hi) = (y0 - r, y0 + r);
        (lo.min(self.y1[i]), hi.max(self.y1[i]))
    }

    /// One component of the interpolated state at `t` (cheaper than [`DenseStep::eval`]).
    pub fn eval_component(&self, t: f64, i: usize) -> f64 {
        let h = self.t1 - self.t0;
        let x = (t - self.t0) / h;
        let x1 = 1.0 - x;
        let c = &self.coef;
        let mut v = c[6][i] * x;
        v = (v + c[5][i]) * x1;
        v = (v + c[4][i]) * x;
        v = (v + c[3][i]) * x1;
        v = (v + c[2][i]) * x;
        v = (v + c[1][i]) * x1;
        v = (v + c[0][i]) * x;
        self.y0[i] + v
    }
}

// ---------------------------------------------------------------------------------------------------
// DOP853 coefficients (Hairer, Nørsett & Wanner; as published with the DOP853 code).

const C: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-01,
    0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    0.333333333333333333333333333333,
    0.25,
    0.307692307692307692307692307692,
    0.651282051282051282051282051282,
    0.6,
    0.857142857142857142857142857142,
    1.0,
    1.0,
    0.1,
    0.2,
    0.777777777777777777777777777778,
];

#[allow(clippy::excessive_precision)]
const A: [[f64; 15]; 16] = {
    let mut a = [[0.0; 15]; 16];
    a[1][0] = 5.26001519587677318785587544488e-2;
    a[2][0] = 1.97250569845378994544595329183e-2;
    a[2][1] = 5.91751709536136983633785987549e-2;
    a[3][0] = 2.95875854768068491816892993775e-2;
    a[3][2] = 8.87627564304205475450678981324e-2;
    a[4][0] = 2.41365134159266685502369798665e-1;
    a[4][2] = -8.84549479328286085344864962717e-1;
    a[4][3] = 9.24834003261792003115737966543e-1;
    a[5][0] = 3.7037037037037037037037037037e-2;
    a[5][3] = 1.70828608729473871279604482173e-1;
    a[5][4] = 1.25467687566822425016691814123e-1;
    a[6][0] = 3.7109375e-2;
    a[6][3] = 1.70252211019544039314978060272e-1;
    a[6][4] = 6.02165389804559606850219397283e-2;
    a[6][5] = -1.7578125e-2;
    a[7][0] = 3.70920001185047927108779319836e-2;
    a[7][3] = 1.70383925712239993810214054705e-1;
    a[7][4] = 1.07262030446373284651809199168e-1;
    a[7][5] = -1.53194377486244017527936158236e-2;
    a[7][6] = 8.27378916381402288758473766002e-3;
    a[8][0] = 6.24110958716075717114429577812e-1;
    a[8][3] = -3.36089262944694129406857109825;
    a[8][4] = -8.68219346841726006818189891453e-1;
    a[8][5] = 2.75920996994467083049415600797e1;
    a[8][6] = 2.01540675504778934086186788979e1;
    a[8][7] = -4.34898841810699588477366255144e1;
    a[9][0] = 4.77662536438264365890433908527e-1;
    a[9][3] = -2.48811461997166764192642586468;
    a[9][4] = -5.90290826836842996371446475743e-1;
    a[9][5] = 2.12300514481811942347288949897e1;
    a[9][6] = 1.52792336328824235832596922938e1;
    a[9][7] = -3.32882109689848629194453265587e1;
    a[9][8] = -2.03312017085086261358222928593e-2;
    a[10][0] = -9.3714243008598732571704021658e-1;
    a[10][3] = 5.18637242884406370830023853209;
    a[10][4] = 1.09143734899672957818500254654;
    a[10][5] = -8.14978701074692612513997267357;
    a[10][6] = -1.85200656599969598641566180701e1;
    a[10][7] = 2.27394870993505042818970056734e1;
    a[10][8] = 2.49360555267965238987089396762;
    a[10][9] = -3.0467644718982195003823669022;
    a[11][0] = 2.27331014751653820792359768449;
    a[11][3] = -1.05344954667372501984066689879e1;
    a[11][4] = -2.00087205822486249909675718444;
    a[11][5] = -1.79589318631187989172765950534e1;
    a[11][6] = 2.79488845294199600508499808837e1;
    a[11][7] = -2.85899827713502369474065508674;
    a[11][8] = -8.87285693353062954433549289258;
    a[11][9] = 1.23605671757943030647266201528e1;
    a[11][10] = 6.43392746015763530355970484046e-1;
    // Row 12 holds the weights b of the 8th-order solution.
    a[12][0] = 5.42937341165687622380535766363e-2;
    a[12][5] = 4.45031289275240888144113950566;
    a[12][6] = 1.89151789931450038304281599044;
    a[12][7] = -5.8012039600105847814672114227;
    a[12][8] = 3.1116436695781989440891606237e-1;
    a[12][9] = -1.52160949662516078556178806805e-1;
    a[12][10] = 2.01365400804030348374776537501e-1;
    a[12][11] = 4.47106157277725905176885569043e-2;
    // Rows 13-15: the three extra stages of the dense output.
    a[13][0] = 5.61675022830479523392909219681e-2;
    a[13][6] = 2.53500210216624811088794765333e-1;
    a[13][7] = -2.46239037470802489917441475441e-1;
    a[13][8] = -1.24191423263816360469010140626e-1;
    a[13][9] = 1.5329179827876569731206322685e-1;
    a[13][10] = 8.20105229563468988491666602057e-3;
    a[13][11] = 7.56789766054569976138603589584e-3;
    a[13][12] = -8.298e-3;
    a[14][0] = 3.18346481635021405060768473261e-2;
    a[14][5] = 2.83009096723667755288322961402e-2;
    a[14][6] = 5.35419883074385676223797384372e-2;
    a[14][7] = -5.49237485713909884646569340306e-2;
    a[14][10] = -1.08347328697249322858509316994e-4;
    a[14][11] = 3.82571090835658412954920192323e-4;
    a[14][12] = -3.40465008687404560802977114492e-4;
    a[14][13] = 1.41312443674632500278074618366e-1;
    a[15][0] = -4.28896301583791923408573538692e-1;
    a[15][5] = -4.69762141536116384314449447206;
    a[15][6] = 7.68342119606259904184240953878;
    a[15][7] = 4.06898981839711007970213554331;
    a[15][8] = 3.56727187455281109270669543021e-1;
    a[15][12] = -1.39902416515901462129418009734e-3;
    a[15][13] = 2.9475147891527723389556272149;
    a[15][14] = -9.15095847217987001081870187138;
    a
};

/// 3rd-order error weights (on stages 0..=12, stage 12 being f at the new point).
const E3: [f64; 13] = {
    let mut e = [0.0; 13];
    let mut i = 0;
    while i < 12 {
        e[i] = A[12][i];
        i += 1;
    }
    e[0] -= 0.244094488188976377952755905512;
    e[8] -= 0.733846688281611857341361741547;
    e[11] -= 0.220588235294117647058823529412e-1;
    e
};

/// 5th-order error weights.
#[allow(clippy::excessive_precision)]
const E5: [f64; 13] = {
    let mut e = [0.0; 13];
    e[0] = 0.1312004499419488073250102996e-1;
    e[5] = -0.1225156446376204440720569753e1;
    e[6] = -0.4957589496572501915214079952;
    e[7] = 0.1664377182454986536961530415e1;
    e[8] = -0.3503288487499736816886487290;
    e[9] = 0.3341791187130174790297318841;
    e[10] = 0.8192320648511571246570742613e-1;
    e[11] = -0.2235530786388629525884427845e-1;
    e
};

/// Dense-output weights for the coefficients 3..=6 (on all 16 stages).
#[allow(clippy::excessive_precision)]
const D: [[f64; 16]; 4] = {
    let mut d = [[0.0; 16]; 4];
    d[0][0] = -0.84289382761090128651353491142e1;
    d[0][5] = 0.56671495351937776962531783590;
    d[0][6] = -0.30689499459498916912797304727e1;
    d[0][7] = 0.23846676565120698287728149680e1;
    d[0][8] = 0.21170345824450282767155149946e1;
    d[0][9] = -0.87139158377797299206789907490;
    d[0][10] = 0.22404374302607882758541771650e1;
    d[0][11] = 0.63157877876946881815570249290;
    d[0][12] = -0.88990336451333310820698117400e-1;
    d[0][13] = 0.18148505520854727256656404962e2;
    d[0][14] = -0.91946323924783554000451984436e1;
    d[0][15] = -0.44360363875948939664310572000e1;
    d[1][0] = 0.10427508642579134603413151009e2;
    d[1][5] = 0.24228349177525818288430175319e3;
    d[1][6] = 0.16520045171727028198505394887e3;
    d[1][7] = -0.37454675472269020279518312152e3;
    d[1][8] = -0.22113666853125306036270938578e2;
    d[1][9] = 0.77334326684722638389603898808e1;
    d[1][10] = -0.30674084731089398182061213626e2;
    d[1][11] = -0.93321305264302278729567221706e1;
    d[1][12] = 0.15697238121770843886131091075e2;
    d[1][13] = -0.31139403219565177677282850411e2;
    d[1][14] = -0.93529243588444783865713862664e1;
    d[1][15] = 0.35816841486394083752465898540e2;
    d[2][0] = 0.19985053242002433820987653617e2;
    d[2][5] = -0.38703730874935176555105901742e3;
    d[2][6] = -0.18917813819516756882830838328e3;
    d[2][7] = 0.52780815920542364900561016686e3;
    d[2][8] = -0.11573902539959630126141871134e2;
    d[2][9] = 0.68812326946963000169666922661e1;
    d[2][10] = -0.10006050966910838403183860980e1;
    d[2][11] = 0.77771377980534432092869265740;
    d[2][12] = -0.27782057523535084065932004339e1;
    d[2][13] = -0.60196695231264120758267380846e2;
    d[2][14] = 0.84320405506677161018159903784e2;
    d[2][15] = 0.11992291136182789328035130030e2;
    d[3][0] = -0.25693933462703749003312586129e2;
    d[3][5] = -0.15418974869023643374053993627e3;
    d[3][6] = -0.23152937917604549567536039109e3;
    d[3][7] = 0.35763911791061412378285349910e3;
    d[3][8] = 0.93405324183624310003907691704e2;
    d[3][9] = -0.37458323136451633156875139351e2;
    d[3][10] = 0.10409964950896230045147246184e3;
    d[3][11] = 0.29840293426660503123344363579e2;
    d[3][12] = -0.43533456590011143754432175058e2;
    d[3][13] = 0.96324553959188282948394950600e2;
    d[3][14] = -0.39177261675615439165231486172e2;
    d[3][15] = -0.14972683625798562581422125276e3;
    d
};

/// Dormand–Prince 8(5,3) integrator with order-7 dense output (see the module docs).
#[derive(Debug, Clone)]
pub struct Dop853<const N: usize> {
    t: f64,
    y: [f64; N],
    f: [f64; N],
    h_abs: f64,
    settings: OdeSettings,
    stats: OdeStats,
    last_rejected: bool,
}

fn rms_norm<const N: usize>(v: &[f64; N], scale: &[f64; N]) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        let r = v[i] / scale[i];
        s += r * r;
    }
    (s / N.max(1) as f64).sqrt()
}

impl<const N: usize> Dop853<N> {
    /// A new integrator at `(t0, y0)`. Validates the settings and the initial state (finite).
    pub fn new<S: OdeSystem<N>>(
        sys: &S,
        t0: f64,
        y0: [f64; N],
        settings: OdeSettings,
    ) -> Result<Self> {
        settings.validate()?;
        let mut s = Self {
            t: t0,
            y: y0,
            f: [0.0; N],
            h_abs: settings.h_init,
            settings,
            stats: OdeStats::default(),
            last_rejected: false,
        };
        s.restart(sys, t0, y0)?;
        Ok(s)
    }

    /// Continues from a new point `(t, y)` (after an event and a reset). Keeps the current step-size
    /// proposal and the counters.
    pub fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        if !t.is_finite() {
            return Err(Error::invalid("t0", t, "must be a finite number"));
        }
        for (i, v) in y.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(
                    format!("y0[{i}]"),
                    *v,
                    "must be a finite number",
                ));
            }
        }
        self.t = t;
        self.y = y;
        self.f = sys.rhs(t, &y);
        self.stats.rhs_evals += 1;
        self.last_rejected = false;
        Ok(())
    }

    /// Sets the next step-size proposal (`0` = choose automatically at the next step).
    pub fn set_step_proposal(&mut self, h: f64) {
        self.h_abs = if h.is_finite() && h > 0.0 { h } else { 0.0 };
    }

    /// The current step-size proposal.
    pub fn step_proposal(&self) -> f64 {
        self.h_abs
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }

    /// Work counters since construction (or the last [`Dop853::reset_stats`]).
    pub fn stats(&self) -> OdeStats {
        self.stats
    }

    /// Zeroes the work counters (the `max_steps` budget starts again).
    pub fn reset_stats(&mut self) {
        self.stats = OdeStats::default();
    }

    /// The settings in use.
    pub fn settings(&self) -> &OdeSettings {
        &self.settings
    }

    fn scale(&self, y0: &[f64; N], y1: &[f64; N]) -> [f64; N] {
        let mut s = [0.0; N];
        for i in 0..N {
            s[i] = self.settings.atol + self.settings.rtol * y0[i].abs().max(y1[i].abs());
            if s[i] == 0.0 {
                s[i] = f64::MIN_POSITIVE;
            }
        }
        s
    }

    fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, span: f64) -> f64 {
        let scale = self.scale(&self.y, &self.y);
        let d0 = rms_norm(&self.y, &scale);
        let d1 = rms_norm(&self.f, &scale);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(span).min(self.settings.h_max);
        let y1: [f64; N] = std::array::from_fn(|i| self.y[i] + h0 * self.f[i]);
        let f1 = sys.rhs(self.t + h0, &y1);
        self.stats.rhs_evals += 1;
        let mut df = [0.0; N];
        for i in 0..N {
            df[i] = f1[i] - self.f[i];
        }
        let d2 = rms_norm(&df, &scale) / h0;
        let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 8.0)
        };
        (100.0 * h0).min(h1).min(self.settings.h_max)
    }

    /// Takes one accepted step towards `t_end` (never past it; the last step lands on `t_end`
    /// exactly) and returns its interpolant. Rejected trial steps are retried internally.
    ///
    /// Errors: `t_end <= t`, step size below `h_min`, or `max_steps` exceeded.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> Result<DenseStep<N>> {
        let mut out = DenseStep::zeroed();
        self.step_into(sys, t_end, &mut out)?;
        Ok(out)
    }

    /// [`Dop853::step`] with the interpolant written into `out` (a driver that keeps one saves
    /// the copies of a returned step, `7 N + 2 N + 2` numbers). On an error `out` is unspecified.
    pub fn step_into<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t_end: f64,
        out: &mut DenseStep<N>,
    ) -> Result<()> {
        if t_end.is_nan() || t_end <= self.t {
            return Err(Error::invalid(
                "t_end",
                t_end,
                format!("must be > the current time {}", self.t),
            ));
        }
        let span = t_end - self.t;
        if self.h_abs <= 0.0 {
            self.h_abs = self.initial_step(sys, span);
        }
        let mut h_abs = self.h_abs.min(self.settings.h_max);
        let t = self.t;
        let y = self.y;
        let mut k = [[0.0; N]; 16];
        k[0] = self.f;
        loop {
            if self.stats.accepted + self.stats.rejected >= self.settings.max_steps {
                return Err(Error::NoConvergence {
                    solver: "dop853",
                    detail: format!(
                        "max_steps = {} exceeded at t = {t}",
                        self.settings.max_steps
                    ),
                });
            }
            let min_step = (10.0 * (next_up(t.abs()) - t.abs())).max(self.settings.h_min);
            if h_abs < min_step {
                return Err(Error::NoConvergence {
                    solver: "dop853",
                    detail: format!(
                        "step size {h_abs:e} fell below the minimum {min_step:e} at t = {t}"
                    ),
                });
            }
            let mut t_new = t + h_abs;
            if t_new >= t_end || (t_end - t_new) < 1e-3 * h_abs {
                t_new = t_end;
            }
            let h = t_new - t;
            // Stages 1..=11, written out one by one: with constant indices the zero weights of
            // `A` are known when compiling, so `combine` is straight-line code (the same operations
            // in the same order as a loop over the stages).
            macro_rules! stage {
                ($($s:literal)+) => {$(
                    let ys = advance(&y, h, &combine(&A[$s][..$s], &k[..$s]));
                    sys.rhs_into(t + C[$s] * h, &ys, &mut k[$s]);
                )+};
            }
            stage!(1 2 3 4 5 6 7 8 9 10 11);
            let y_new = advance(&y, h, &combine(&A[12][..12], &k[..12]));
            let finite = y_new.iter().all(|v| v.is_finite());
            let f_new = if finite {
                sys.rhs(t_new, &y_new)
            } else {
                [f64::NAN; N]
            };
            self.stats.rhs_evals += 12;
            k[12] = f_new;
            let err = if finite && f_new.iter().all(|v| v.is_finite()) {
                let scale = self.scale(&y, &y_new);
                let a5 = combine(&E5, &k[..13]);
                let a3 = combine(&E3, &k[..13]);
                let mut e5 = 0.0;
                let mut e3 = 0.0;
                for i in 0..N {
                    let r5 = a5[i] / scale[i];
                    let r3 = a3[i] / scale[i];
                    e5 += r5 * r5;
                    e3 += r3 * r3;
                }
                if e5 == 0.0 && e3 == 0.0 {
                    0.0
                } else {
                    h * e5 / ((e5 + 0.01 * e3) * N as f64).sqrt()
                }
            } else {
                f64::INFINITY
            };
            if err <= 1.0 {
                let mut factor = if err == 0.0 {
                    self.settings.max_growth
                } else {
                    (self.settings.safety * inv_eighth_root(err)).min(self.settings.max_growth)
                };
                if self.last_rejected {
                    factor = factor.min(1.0);
                }
                self.stats.accepted += 1;
                self.last_rejected = false;
                // Dense output: three extra stages.
                stage!(13 14 15);
                self.stats.rhs_evals += 3;
                let coef = &mut out.coef;
                for i in 0..N {
                    let dy = y_new[i] - y[i];
                    coef[0][i] = dy;
                    coef[1][i] = h * k[0][i] - dy;
                    coef[2][i] = 2.0 * dy - h * (f_new[i] + k[0][i]);
                }
                for r in 0..4 {
                    let acc = combine(&D[r], &k);
                    for i in 0..N {
                        coef[3 + r][i] = h * acc[i];
                    }
                }
                // Keep the proposal from a step shortened only to land on t_end.
                self.h_abs = if t_new == t_end && h < h_abs {
                    h_abs.max(h * factor)
                } else {
                    h * factor
                }
                .min(self.settings.h_max);
                self.t = t_new;
                self.y = y_new;
                self.f = f_new;
                out.t0 = t;
                out.t1 = t_new;
                out.y0 = y;
                out.y1 = y_new;
                return Ok(());
            }
            self.stats.rejected += 1;
            self.last_rejected = true;
            let factor = if err.is_finite() {
                (self.settings.safety * inv_eighth_root(err)).max(0.2)
            } else {
                0.2
            };
            h_abs = h * factor;
        }
    }
}

/// `sum_j w[j] k[j]`, component by component, the terms added in the order of `j` from `0.0`.
///
/// This is the stage combination of every Runge–Kutta sum of [`Dop853::step`]. The loop over the
/// components is innermost, so it runs over contiguous memory and vectorises; each component still
/// sees the same operations in the same order as a dot product over `j`, so the result is the same
/// to the bit. Terms with a zero weight are skipped: the sum starts at `+0.0` and is never `-0.0`
/// (a sum is `-0.0` only when both terms are), so adding `0 * k = +-0` leaves it unchanged for finite
/// `k` (a non-finite stage makes the step non-finite either way, through the non-zero weights of the
/// later stages).
#[inline(always)]
fn combine<const N: usize>(w: &[f64], k: &[[f64; N]]) -> [f64; N] {
    let mut acc = [0.0; N];
    for (&wj, kj) in w.iter().zip(k) {
        if wj != 0.0 {
            for i in 0..N {
                acc[i] += wj * kj[i];
            }
        }
    }
    acc
}

/// `y + h * d`, component by component.
#[inline(always)]
fn advance<const N: usize>(y: &[f64; N], h: f64, d: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += h * d[i];
    }
    out
}

/// `x^(-1/8)` (the step-size exponent of an order-7 error estimate), by three square roots.
fn inv_eighth_root(x: f64) -> f64 {
    1.0 / x.sqrt().sqrt().sqrt()
}

fn next_up(x: f64) -> f64 {
    // Smallest double above a finite, non-negative x.
    if x == 0.0 {
        f64::from_bits(1)
    } else {
        f64::from_bits(x.to_bits() + 1)
    }
}

// ---------------------------------------------------------------------------------------------------
// Events

/// Which crossings of an event function count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    /// From negative to non-negative.
    Rising,
    /// From positive to non-positive.
    Falling,
    /// Both.
    Either,
}

/// The direction of a located crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sense {
    /// `g` went from negative to non-negative.
    Rising,
    /// `g` went from positive to non-positive.
    Falling,
}

impl Direction {
    fn admits(self, c: Sense) -> bool {
        matches!(
            (self, c),
            (Direction::Either, _)
                | (Direction::Rising, Sense::Rising)
                | (Direction::Falling, Sense::Falling)
        )
    }
}

/// A located event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit {
    /// Index of the event function that crossed.
    pub index: usize,
    /// Time of the crossing (Brent-refined on the dense output).
    pub t: f64,
    /// Direction of the crossing.
    pub crossing: Sense,
}

/// Largest number of sub-intervals per step for the event search.
pub const MAX_SAMPLES: usize = 32;

/// How events are searched for inside a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventSettings {
    /// Number of sub-intervals each step is sampled on (1 to [`MAX_SAMPLES`]; 8 by default).
    pub samples: usize,
    /// Search for grazing dips between samples (see the module docs). On by default.
    pub grazing_search: bool,
}

impl Default for EventSettings {
    fn default() -> Self {
        Self {
            samples: 8,
            grazing_search: true,
        }
    }
}

/// Brent's bracketed root finder (zeroin) for `f` on `[a, b]` with `f(a) = fa`, `f(b) = fb` of opposite
/// signs (or one of them zero). Returns a point within a few ulps of a root, on the side of `b`: the
/// value there is zero or has the sign of `fb`. (For events this means the returned time lies just
/// after the crossing, so a driver that restarts there sees the new sign.) A thin wrapper of
/// [`crate::roots::brent_after_crossing`], which shares its iteration with [`crate::roots::brent`].
#[inline]
pub fn brent_root(f: impl FnMut(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    crate::roots::brent_after_crossing(f, a, b, fa, fb)
}

/// Searches `[a, c]` (with `s*g` at the interior point `b` below both ends) for a point where `s*g <= 0`,
/// by golden-section minimisation of `s*g`. Returns that point and its value.
fn golden_dip(
    mut sg: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut c: f64,
    mut fb: f64,
) -> Option<(f64, f64)> {
    const R: f64 = 0.381_966_011_250_105_1;
    let width0 = c - a;
    for _ in 0..80 {
        if fb <= 0.0 {
            return Some((b, fb));
        }
        if c - a <= 1e-12 * width0 + 4.0 * f64::EPSILON * b.abs() {
            return None;
        }
        // Probe the larger side.
        let (x, left) = if b - a > c - b {
            (b - R * (b - a), true)
        } else {
            (b + R * (c - b), false)
        };
        let fx = sg(x);
        if fx <= 0.0 {
            return Some((x, fx));
        }
        if fx < fb {
            if left {
                c = b;
            } else {
                a = b;
            }
            b = x;
            fb = fx;
        } else if left {
            a = x;
        } else {
            c = x;
        }
    }
    None
}

/// Finds the earliest admitted crossing of the event functions inside `step` (see the module docs for
/// the treatment of a zero at the start, of grazing and of a zero at a sample).
///
/// `g(i, t, y)` evaluates event function `i`; `directions[i]` is its filter. Returns `None` when no
/// admitted crossing lies in `(t0, t1]`.
pub fn locate_first_event<const N: usize, G>(
    step: &DenseStep<N>,
    directions: &[Direction],
    mut g: G,
    settings: &EventSettings,
) -> Option<EventHit>
where
    G: FnMut(usize, f64, &[f64; N]) -> f64,
{
    let m = settings.samples.clamp(1, MAX_SAMPLES);
    let (t0, t1) = (step.t0, step.t1);
    let h = t1 - t0;
    // The states at the samples, shared by all event functions (only the `m + 1` in use are
    // written: a fixed array of `MAX_SAMPLES + 1` would be zeroed whole on every call).
    let mut ys: Vec<[f64; N]> = Vec::with_capacity(m + 1);
    ys.push(step.y0);
    for j in 1..m {
        ys.push(step.eval(t0 + h * (j as f64) / (m as f64)));
    }
    ys.push(step.y1);
    let mut best: Option<EventHit> = None;
    for (idx, &dir) in directions.iter().enumerate() {
        let t_limit = best.map_or(t1, |b| b.t);
        if let Some(hit) = first_crossing(step, &ys, idx, dir, &mut g, m, t_limit, h, settings) {
            match best {
                Some(b) if b.t <= hit.t => {}
                _ => best = Some(hit),
            }
        }
    }
    best
}

#[allow(clippy::too_many_arguments)]
fn first_crossing<const N: usize, G>(
    step: &DenseStep<N>,
    ys: &[[f64; N]],
    idx: usize,
    dir: Direction,
    g: &mut G,
    m: usize,
    t_limit: f64,
    h: f64,
    settings: &EventSettings,
) -> Option<EventHit>
where
    G: FnMut(usize, f64, &[f64; N]) -> f64,
{
    let (t0, t1) = (step.t0, step.t1);
    let ge = |t: f64, g: &mut G| -> f64 {
        if t == t1 {
            g(idx, t, &step.y1)
        } else {
            let y = step.eval(t);
            g(idx, t, &y)
        }
    };
    let sample_t = |j: usize| -> f64 {
        if j >= m {
            t1
        } else {
            t0 + h * (j as f64) / (m as f64)
        }
    };
    // Left reference: (t, g) with g != 0.
    let g0 = g(idx, t0, &step.y0);
    let mut hist: [(f64, f64); 3] = [(t0, g0); 3];
    let mut nhist = 1usize;
    let mut j = 1usize;
    if g0 == 0.0 {
        // Zero at the start: the sign just after the start decides; not an event in itself.
        let tp = t0 + h * (2.0f64).powi(-20);
        let gp = ge(tp, g);
        if gp != 0.0 {
            hist[0] = (tp, gp);
        } else {
            let mut found = false;
            while j <= m {
                let t = sample_t(j);
                let gv = g(idx, t, &ys[j]);
                j += 1;
                if gv != 0.0 {
                    hist[0] = (t, gv);
                    found = true;
                    break;
                }
            }
            if !found {
                return None;
            }
        }
    }
    let refine = |ta: f64, ga: f64, tb: f64, gb: f64, g: &mut G| -> f64 {
        let mut f = |t: f64| ge(t, g);
        brent_root(&mut f, ta, tb, ga, gb)
    };
    let crossing_of = |ga: f64| {
        if ga < 0.0 {
            Sense::Rising
        } else {
            Sense::Falling
        }
    };
    while j <= m {
        let t = sample_t(j);
        let gv_sample = j;
        j += 1;
        if hist[nhist - 1].0 >= t_limit {
            // An earlier crossing of another function is already known.
            return None;
        }
        let gv = g(idx, t, &ys[gv_sample]);
        let (ta, ga) = hist[nhist - 1];
        if gv == 0.0 || (gv > 0.0) != (ga > 0.0) {
            let c = crossing_of(ga);
            if dir.admits(c) {
                let tr = if gv == 0.0 {
                    t
                } else {
                    refine(ta, ga, t, gv, g)
                };
                return Some(EventHit {
                    index: idx,
                    t: tr,
                    crossing: c,
                });
            }
            if gv != 0.0 {
                hist[0] = (t, gv);
                nhist = 1;
            }
            continue;
        }
        // Same sign: record and look for a grazing dip.
        if nhist < 3 {
            hist[nhist] = (t, gv);
            nhist += 1;
        } else {
            hist[0] = hist[1];
            hist[1] = hist[2];
            hist[2] = (t, gv);
        }
        if settings.grazing_search && nhist >= 2 {
            let s = if gv > 0.0 { 1.0 } else { -1.0 };
            let sg_at = |t: f64, g: &mut G| s * ge(t, g);
            let mut dip: Option<(f64, f64, f64, f64)> = None; // (a, b, c, s*g(b))
            if nhist == 3 {
                let (ta, ga) = hist[0];
                let (tb, gb) = hist[1];
                let (tc, gc) = hist[2];
                let (fa, fb, fc) = (s * ga, s * gb, s * gc);
                if fb < fa && fb <= fc && fb <= 4.0 * ((fa - fb) + (fc - fb)) {
                    dip = Some((ta, tb, tc, fb));
                }
            }
            // End sub-intervals: a parabola through the last three samples with its vertex inside
            // the first or last sub-interval.
            if dip.is_none() && nhist == 3 && (j == 3 || t == t1) {
                let (xa, fa) = (hist[0].0, s * hist[0].1);
                let (xb, fb) = (hist[1].0, s * hist[1].1);
                let (xc, fc) = (hist[2].0, s * hist[2].1);
                let den = (xb - xa) * (fb - fc) - (xb - xc) * (fb - fa);
                if den != 0.0 {
                    let num = (xb - xa).powi(2) * (fb - fc) - (xb - xc).powi(2) * (fb - fa);
                    let xv = xb - 0.5 * num / den;
                    let (lo, hi) = if j == 3 { (xa, xb) } else { (xb, xc) };
                    if xv > lo && xv < hi {
                        let fv = sg_at(xv, g);
                        let (flo, fhi) = if j == 3 { (fa, fb) } else { (fb, fc) };
                        if fv < flo && fv < fhi && fv <= 4.0 * ((flo - fv) + (fhi - fv)) {
                            dip = Some((lo, xv, hi, fv));
                        }
                    }
                }
            }
            if let Some((a, b, c, fb)) = dip {
                let found = golden_dip(|t| sg_at(t, g), a, b, c, fb);
                if let Some((tx, _)) = found {
                    let gx = ge(tx, g);
                    let ga = s * (s * ge(a, g)).abs().max(f64::MIN_POSITIVE);
                    let cr = crossing_of(ga);
                    if dir.admits(cr) {
                        let tr = refine(a, ga, tx, gx, g);
                        return Some(EventHit {
                            index: idx,
                            t: tr,
                            crossing: cr,
                        });
                    }
                    // The way back out of the dip is the opposite crossing.
                    let back = match cr {
                        Sense::Rising => Sense::Falling,
                        Sense::Falling => Sense::Rising,
                    };
                    if dir.admits(back) && gx != 0.0 {
                        let gc = ge(c, g);
                        if (gc > 0.0) != (gx > 0.0) && gc != 0.0 {
                            let tr = refine(tx, gx, c, gc, g);
                            return Some(EventHit {
                                index: idx,
                                t: tr,
                                crossing: back,
                            });
                        }
                    }
                }
            }
        }
    }
    None
}

/// A reproducible sequence of uniform numbers in `[-0.5, 0.5)` from `seed` (xorshift64), for the
/// tests' random cases.
#[cfg(test)]
pub(crate) fn uniform_sequence(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`combine`] (components innermost, zero weights skipped) gives the same bits as the
    /// per-component dot product over all weights that it replaced in [`Dop853::step`], for every
    /// row of the method's tables (the paper's report and its regression digest depend on every
    /// bit of the integrator).
    #[test]
    fn combine_matches_per_component_dot_products_bit_for_bit() {
        let mut next = uniform_sequence(0x9e37_79b9_7f4a_7c15);
        let rows: Vec<&[f64]> = (1..16)
            .map(|s| &A[s][..s])
            .chain([&E5[..], &E3[..]])
            .chain(D.iter().map(|r| &r[..]))
            .collect();
        for trial in 0..100 {
            let mut k = [[0.0; 5]; 16];
            for (j, kj) in k.iter_mut().enumerate() {
                for (i, v) in kj.iter_mut().enumerate() {
                    *v = if (trial + i + j) % 11 == 0 {
                        0.0
                    } else {
                        next() * 10f64.powi(((i + j) % 7) as i32 - 3)
                    };
                }
            }
            for w in &rows {
                let fast = combine(w, &k[..w.len()]);
                for (i, f) in fast.iter().enumerate() {
                    let mut acc = 0.0;
                    for (j, kj) in k.iter().enumerate().take(w.len()) {
                        acc += w[j] * kj[i];
                    }
                    assert_eq!(f.to_bits(), acc.to_bits(), "trial {trial} component {i}");
                }
            }
        }
    }
}
