//! The DOP853 core: the method's coefficients, the step with its error estimate and step-size
//! control ([`Dop853`]; the *Method* section of [the module tour](super)).

use super::*;

// DOP853 coefficients (Hairer, Nørsett & Wanner; as published with the DOP853 code).

pub(super) const C: [f64; 16] = [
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
pub(super) const A: [[f64; 15]; 16] = {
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
pub(super) const E3: [f64; 13] = {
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
pub(super) const E5: [f64; 13] = {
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
pub(super) const D: [[f64; 16]; 4] = {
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

/// The weighted RMS norm of `v`, averaged over `len` components ([`OdeSystem::norm_len`]).
pub(super) fn rms_norm<const N: usize>(v: &[f64; N], scale: &[f64; N], len: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        let r = v[i] / scale[i];
        s += r * r;
    }
    (s / len.max(1) as f64).sqrt()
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
    pub(crate) fn set_step_proposal(&mut self, h: f64) {
        self.h_abs = if h.is_finite() && h > 0.0 { h } else { 0.0 };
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

    pub(super) fn scale(&self, y0: &[f64; N], y1: &[f64; N]) -> [f64; N] {
        let tol = self.settings.tolerances;
        let mut s = [0.0; N];
        for i in 0..N {
            s[i] = tol.atol + tol.rtol * y0[i].abs().max(y1[i].abs());
            if s[i] == 0.0 {
                s[i] = f64::MIN_POSITIVE;
            }
        }
        s
    }

    pub(super) fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, span: f64) -> f64 {
        let scale = self.scale(&self.y, &self.y);
        let len = sys.norm_len();
        let d0 = rms_norm(&self.y, &scale, len);
        let d1 = rms_norm(&self.f, &scale, len);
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
        let d2 = rms_norm(&df, &scale, len) / h0;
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
    pub(crate) fn step_into<S: OdeSystem<N>>(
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
        crate::cancel::check()?;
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
                    h * e5 / ((e5 + 0.01 * e3) * sys.norm_len() as f64).sqrt()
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
pub(super) fn combine<const N: usize>(w: &[f64], k: &[[f64; N]]) -> [f64; N] {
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
pub(super) fn advance<const N: usize>(y: &[f64; N], h: f64, d: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += h * d[i];
    }
    out
}

/// `x^(-1/8)` (the step-size exponent of an order-7 error estimate), by three square roots.
pub(super) fn inv_eighth_root(x: f64) -> f64 {
    1.0 / x.sqrt().sqrt().sqrt()
}

pub(super) fn next_up(x: f64) -> f64 {
    // Smallest double above a finite, non-negative x.
    if x == 0.0 {
        f64::from_bits(1)
    } else {
        f64::from_bits(x.to_bits() + 1)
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
