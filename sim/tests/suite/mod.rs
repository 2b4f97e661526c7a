mod arm;
#[cfg(feature = "render")]
mod detect;
#[cfg(feature = "physics")]
mod physics;
#[cfg(feature = "render")]
mod render;
