//! The solver's one integration-test binary (modules in `suite/`).
mod suite;
