//! Every error source between what happened and what the solver is given, one file each:
//!
//! * [`robot`]: the arm's joint error (DH errors of the real arm, joint offsets, encoder noise)
//!   and the noise on the pose its controller reports;
//! * [`image`]: the image sensor applied to a rendered radiance image (blur, exposure,
//!   vignetting, contrast, shot and read noise, quantisation);
//! * [`pixel`]: the analytic observer's Gaussian noise on exact pixel positions.
//!
//! Each draws from an injected `&mut impl Rng`, so a caller owns one stream per source.

pub mod image;
pub mod pixel;
pub mod robot;
