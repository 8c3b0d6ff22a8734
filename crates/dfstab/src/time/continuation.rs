//! Continuation of exact periodic orbits (in progress).
