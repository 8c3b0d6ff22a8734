//! Test oracles shared by the integration tests.

pub mod paper_sim;
