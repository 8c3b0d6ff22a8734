//! The orbit an attractor study's run settles on, with every element's input amplitude over it
//! for a chain or a ring (issue 24 item 4: the same output as a single element's, the
//! per-element amplitudes added, [`MultiReturnOrbit::amplitudes`]).

use super::{AttractorSettings, MultiReturnOrbit};
use crate::error::Result;
use crate::time::chain::orbit::amplitudes_n;
use crate::time::{dispatch, TimeLoop};

/// `orbit` of the loop `tl` ([`super::study_loop`]) with its amplitudes filled for a chain or a
/// ring, integrated over one period from its section point with the study's orbit settings (a
/// single element's orbit as it is).
///
/// # Errors
///
/// A failed run over the period.
pub(super) fn with_amplitudes(
    tl: &TimeLoop,
    mut orbit: MultiReturnOrbit,
    settings: &AttractorSettings,
) -> Result<MultiReturnOrbit> {
    if tl.chain.is_some() {
        orbit.amplitudes = dispatch!(
            tl.integration_order(),
            amplitudes_n(tl, &orbit.state, orbit.period, &settings.orbit())
        )?;
    }
    Ok(orbit)
}
