//! A crate whose two modules import each other: scripts/check-imports must refuse it.
mod a;
mod b;
