//! The bad-input corpus's cases of a run's start: resolved by the library's
//! `dfstab::time::start::RunStart` (as Python's), whose refusals name the key. Appended to
//! [`super::corpus`]'s; `@loop.toml` is its saturation loop fixture.

/// The cases: (arguments, text the one error line must contain).
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: Vec<(&[&'static str], &'static str)> = vec![
        (&["simulate", "--loop", "@loop.toml", "--x0", "1"], "`x0`"),
        (
            &["simulate", "--loop", "@loop.toml", "--theta0-deg", "3"],
            "`theta0_deg`",
        ),
        (
            &["simulate", "--loop", "@loop.toml", "--beta-init-deg", "3"],
            "`beta_init_deg`",
        ),
        (
            &["simulate", "--x0", "0,0,0", "--theta0-deg", "3"],
            "both set the start",
        ),
        (
            &["orbit", "--near-cycle", "1:2", "--theta0-deg", "3"],
            "both set the start",
        ),
        (
            &["simulate", "--near-cycle", "1:2", "--x0", "0,0,0"],
            "both set the start",
        ),
    ];
    c.into_iter().map(|(a, t)| (a.to_vec(), t)).collect()
}
