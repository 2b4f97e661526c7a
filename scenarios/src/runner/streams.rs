//! The independent random streams of a trial: one ChaCha8 stream per trial and source, so a
//! source's draws do not move when another source draws more, and trials do not depend on the
//! thread count.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The independent random streams of a trial.
#[derive(Clone, Copy)]
pub(crate) enum Stream {
    /// Spread and test station poses.
    Poses = 0,
    /// Joint offsets, DH errors, encoder and reported-pose noise.
    Robot = 1,
    /// Image or pixel noise.
    Images = 2,
    /// Which calibration stations carry gross errors, and the errors.
    Outliers = 3,
    /// The trial's rig placement and board mount.
    Setup = 4,
    /// The trial's rig calibration error (`[rig_error]` sigmas).
    RigError = 5,
    /// A station plan's candidates (not a trial's: the index is the candidates' chunk).
    Plan = 6,
}

/// Trial `trial`'s stream `which` of the master `seed`: ChaCha8 stream `(trial << 8) + which`.
pub(crate) fn stream(seed: u64, trial: usize, which: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((trial as u64) << 8) | which as u64);
    rng
}
