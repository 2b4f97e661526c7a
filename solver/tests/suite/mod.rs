mod common;
mod degenerate;
mod detect;
mod exact;
mod fixtures;
mod noise;
