mod arm;
#[cfg(feature = "physics")]
mod physics;
