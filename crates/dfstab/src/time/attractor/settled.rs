//! The orbit an attractor study's run settles on, with every element's input amplitude over it
//! for a chain or a ring (issue 24 item 4: the same output as a single element's, the
//! per-element amplitudes added).

use std::ops::Deref;

use serde::{Deserialize, Serialize};

use super::{AttractorSettings, MultiReturnOrbit};
use crate::error::Result;
use crate::time::chain::orbit::amplitudes_n;
use crate::time::{dispatch, TimeLoop};

/// The stable orbit the run settles on ([`MultiReturnOrbit`], whose fields it derefs to and
/// whose JSON it keeps), and `amplitudes`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SettledOrbit {
    /// The orbit Newton converges to from the run's end.
    #[serde(flatten)]
    pub orbit: MultiReturnOrbit,
    /// A chain's or a ring's: the fundamental amplitude of every element's input over the
    /// orbit's period, from the first (the chain's input `e`), in each element's input units, as
    /// `orbit` reports them ([`crate::time::chain::orbit::element_amplitudes`]); empty (absent
    /// from the JSON) for a single element.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amplitudes: Vec<f64>,
}

impl Deref for SettledOrbit {
    type Target = MultiReturnOrbit;
    fn deref(&self) -> &MultiReturnOrbit {
        &self.orbit
    }
}

impl SettledOrbit {
    /// `orbit` of the loop `tl` ([`super::study_loop`]) with its amplitudes, integrated over one
    /// period from its section point with the study's orbit settings.
    ///
    /// # Errors
    ///
    /// A failed run over the period.
    pub(super) fn of(
        tl: &TimeLoop,
        orbit: MultiReturnOrbit,
        settings: &AttractorSettings,
    ) -> Result<Self> {
        let amplitudes = if tl.chain.is_some() {
            dispatch!(
                tl.integration_order(),
                amplitudes_n(tl, &orbit.state, orbit.period, &settings.orbit())
            )?
        } else {
            Vec::new()
        };
        Ok(SettledOrbit { orbit, amplitudes })
    }
}
