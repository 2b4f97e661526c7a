//! The sim crate's one integration-test binary (modules in `suite/`).
#![allow(clippy::unwrap_used)] // test helpers: a panic is how a test fails
mod suite;
