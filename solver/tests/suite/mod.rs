mod common;
mod degenerate;
mod detect;
mod exact;
mod eye_in_hand;
mod fixtures;
mod noise;
mod pnp;
