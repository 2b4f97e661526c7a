mod camera;
#[cfg(feature = "files")]
mod camera_files;
#[cfg(feature = "png")]
mod charuco;
mod common;
mod degenerate;
mod design;
mod detect;
mod exact;
mod eye_in_hand;
mod fixtures;
mod monocular;
mod noise;
mod pnp;
mod quality;
mod rig;
mod scatter;
mod time;
