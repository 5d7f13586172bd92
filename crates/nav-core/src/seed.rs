//! Seeds of a run: one per (run seed, trial, stream).
//!
//! Every random draw of trial k of a run seeded S comes from seeds derived
//! here, so the radio map of `qosnav radio-map --seed S --trial k` is the one
//! the simulation of trial k uses, and both methods of a trial see the same
//! draws (their difference is paired).

/// What a derived seed is for. Streams keep draws independent of each other:
/// an AGV's destination sequence does not depend on how many normals the
/// shadowing field took.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The shadowing field of the trial.
    Shadowing,
    /// The start points of the AGVs.
    Starts,
    /// The destination sequence of AGV `n`.
    Destinations(u32),
    /// The measurements of `radio.estimate.samples`: their cells and noise.
    Measurements,
}

impl Stream {
    fn id(self) -> u64 {
        match self {
            Stream::Shadowing => 1,
            Stream::Starts => 2,
            Stream::Destinations(n) => 0x100 + u64::from(n),
            Stream::Measurements => 3,
        }
    }
}

/// SplitMix64's finaliser: a bijection on u64 that mixes every input bit into
/// every output bit.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of trial `trial` of a run seeded `run_seed`.
pub fn trial_seed(run_seed: u64, trial: u64) -> u64 {
    mix64(mix64(run_seed) ^ trial)
}

/// The seed of one stream of one trial.
pub fn stream_seed(run_seed: u64, trial: u64, stream: Stream) -> u64 {
    mix64(trial_seed(run_seed, trial) ^ mix64(stream.id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_trials_differ() {
        let mut seen = std::collections::HashSet::new();
        for s in 0..4 {
            for k in 0..64 {
                for st in [
                    Stream::Shadowing,
                    Stream::Starts,
                    Stream::Destinations(0),
                    Stream::Destinations(2),
                    Stream::Measurements,
                ] {
                    assert!(seen.insert(stream_seed(s, k, st)));
                }
            }
        }
    }
}
