mod common;
mod degenerate;
mod exact;
mod fixtures;
mod noise;
