//! The limits every entry point applies the same way (command line, loop files, studies, Python):
//! the ranges of the engine's parameters that the analyses support.

/// Largest engine natural frequency `wn`, rad/s: the describing-function searches go down to
/// `w = 0.05` rad/s ([`crate::balance::SearchBox::default`]) and the engine's steady states are
/// enumerated for frequency ratios `w/wn >= 1e-3` ([`crate::actuator::MIN_ENUMERATION_OMEGA`]),
/// so `wn <= 0.05 / 1e-3 = 50` rad/s.
pub const MAX_ENGINE_WN: f64 = 50.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_engine_bound_follows_from_the_search_box_and_the_enumeration() {
        let w_min = crate::balance::SearchBox::default().w_min;
        let bound = w_min / crate::actuator::MIN_ENUMERATION_OMEGA;
        assert!(
            (bound - MAX_ENGINE_WN).abs() <= 1e-12 * MAX_ENGINE_WN,
            "{bound}"
        );
    }
}
