mod arm;
#[cfg(feature = "physics")]
mod physics;
#[cfg(feature = "render")]
mod render;
