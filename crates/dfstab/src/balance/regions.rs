//! The four regions of figure 11: verdicts and fates of a loop from its limit cycles.

use super::*;

/// What the loop does for given gains (figure 11). Only limit cycles on attracting
/// describing-function branches with a definite stability count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// Linearly stable and no limit cycle: every disturbance in the search box decays.
    Stable,
    /// Linearly stable, but an unstable limit cycle at `sigma` bounds the region of attraction:
    /// disturbances with `beta0/beta_l < sigma` decay, larger ones do not.
    StableBelow {
        /// Threshold amplitude ratio (the lowest unstable limit cycle).
        sigma: f64,
    },
    /// Linearly unstable; the motion settles on the stable limit cycle `(sigma, w)`.
    StableLimitCycle {
        /// Amplitude ratio of the limit cycle.
        sigma: f64,
        /// Its frequency, rad/s.
        w: f64,
    },
    /// Linearly unstable and no stable limit cycle: the motion grows out of the search box.
    Divergent,
}

pub(super) fn usable(lcs: &[LimitCycle]) -> Vec<&LimitCycle> {
    let mut v: Vec<&LimitCycle> = lcs
        .iter()
        .filter(|c| c.df_attracting && c.stability != Stability::Indeterminate)
        .collect();
    v.sort_by(|a, b| a.sigma.total_cmp(&b.sigma));
    v
}

/// The figure-11 verdict from the limit cycles and the linear (`sigma -> 0`) stability.
pub fn verdict(lcs: &[LimitCycle], linearly_stable: bool) -> Verdict {
    let v = usable(lcs);
    if linearly_stable {
        match v.iter().find(|c| c.stability == Stability::Unstable) {
            Some(c) => Verdict::StableBelow { sigma: c.sigma },
            None => Verdict::Stable,
        }
    } else {
        match v.iter().find(|c| c.stability == Stability::Stable) {
            Some(c) => Verdict::StableLimitCycle {
                sigma: c.sigma,
                w: c.w,
            },
            None => Verdict::Divergent,
        }
    }
}

/// Where a disturbance of amplitude ratio `sigma` goes, in the slowly-varying-amplitude picture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Fate {
    /// Decays to the equilibrium.
    Decays,
    /// Settles on the stable limit cycle of amplitude ratio `sigma`.
    LimitCycle {
        /// The limit cycle's amplitude ratio.
        sigma: f64,
    },
    /// Grows out of the search box.
    Diverges,
}

/// The fate of amplitude `sigma`: between consecutive limit cycles the amplitude moves monotonically,
/// upward just above an unstable limit cycle (or above 0 when linearly unstable), downward otherwise.
pub fn fate(lcs: &[LimitCycle], linearly_stable: bool, sigma: f64) -> Fate {
    let v = usable(lcs);
    let k = v.iter().take_while(|c| c.sigma < sigma).count();
    let grows = if k == 0 {
        !linearly_stable
    } else {
        v[k - 1].stability == Stability::Unstable
    };
    if grows {
        match v.get(k) {
            Some(c) if c.stability == Stability::Stable => Fate::LimitCycle { sigma: c.sigma },
            _ => Fate::Diverges,
        }
    } else if k > 0 && v[k - 1].stability == Stability::Stable {
        Fate::LimitCycle {
            sigma: v[k - 1].sigma,
        }
    } else {
        Fate::Decays
    }
}

/// Limit cycles and verdict for one gain set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Attitude gain.
    pub a0: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// Whether the linear loop (`sigma -> 0`, engine transfer function) is stable (linear.rs).
    pub linearly_stable: bool,
    /// The limit cycles.
    pub limit_cycles: LimitCycles,
    /// Figure-11 verdict.
    pub verdict: Verdict,
}

/// Limit cycles and verdict of the loop with plant `plant`, gains `a0`, `a1`; the linear verdict is
/// that of the loop with the linear engine `(xi, wn)` (the `sigma -> 0` limit of the engine's `N`).
pub fn case<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    plant: &Tf,
    xi: f64,
    wn: f64,
    a0: f64,
    a1: f64,
) -> Result<Case> {
    require_positive("a1", a1)?;
    let set = linear::stable_set(plant, &linear::LoopParams::new(xi, wn, a0)?);
    let linearly_stable = set.stable_a1.iter().any(|iv| iv.contains(a1));
    let lp = LinearPart::paper(plant, a0, a1);
    let limit_cycles = limit_cycles(table, &lp)?;
    let verdict = verdict(&limit_cycles.cycles, linearly_stable);
    Ok(Case {
        a0,
        a1,
        linearly_stable,
        limit_cycles,
        verdict,
    })
}

/// The figure-11 map over `(a1, sigma)` for one `a0`: `fates[i][j]` for `a1s[i]`, `sigmas[j]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionMap {
    /// Attitude gain.
    pub a0: f64,
    /// Rate gains (rows).
    pub a1s: Vec<f64>,
    /// Amplitude ratios (columns).
    pub sigmas: Vec<f64>,
    /// Fates.
    pub fates: Vec<Vec<Fate>>,
    /// Verdict per rate gain.
    pub verdicts: Vec<Verdict>,
}

/// Computes a [`RegionMap`] (parallel over `a1s`).
pub fn region_map<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    plant: &Tf,
    xi: f64,
    wn: f64,
    a0: f64,
    a1s: &[f64],
    sigmas: &[f64],
) -> Result<RegionMap> {
    use rayon::prelude::*;
    let rows = a1s
        .par_iter()
        .map(|&a1| {
            let c = case(table, plant, xi, wn, a0, a1)?;
            let f: Vec<Fate> = sigmas
                .iter()
                .map(|&s| fate(&c.limit_cycles.cycles, c.linearly_stable, s))
                .collect();
            Ok((f, c.verdict))
        })
        .collect::<Result<Vec<_>>>()?;
    let (fates, verdicts) = rows.into_iter().unzip();
    Ok(RegionMap {
        a0,
        a1s: a1s.to_vec(),
        sigmas: sigmas.to_vec(),
        fates,
        verdicts,
    })
}
