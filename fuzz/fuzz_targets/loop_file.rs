//! The loop-file parser `dfstab::loopfile::parse`, then `LoopSpec::build` and the cheap queries
//! every command makes of the loop it built (search box, characteristic polynomial parts).
//!
//! Invariants: no panic; a built loop has a finite gain and a search box with finite, ordered
//! ranges.
#![no_main]

use dfstab::loopfile;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(spec) = loopfile::parse(text) else {
        return;
    };
    let Ok(lp) = spec.build() else {
        return;
    };
    assert!(
        lp.gain.value.is_finite(),
        "built loop with gain {}",
        lp.gain.value
    );
    let bx = lp.search_box();
    assert!(
        bx.sigma_min.is_finite()
            && bx.sigma_max.is_finite()
            && bx.w_min.is_finite()
            && bx.w_max.is_finite()
            && bx.sigma_min < bx.sigma_max
            && bx.w_min < bx.w_max,
        "bad search box {bx:?} for {spec:?}"
    );
    let _ = lp.char_poly_parts();
    let _ = lp.linearisation();
});
