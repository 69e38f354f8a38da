//! One random stream per purpose (design.md, "Determinism").
//!
//! Every random draw of a trial comes from a stream keyed by what it is for — the true
//! robot, one touch of one calibration, one pin alignment, one verification touch of one
//! method — never by the order in which draws happen. So adding a method, a stylus or a
//! repeat, or a touch that faults early, changes no other draw; and every model draws
//! the same numbers whatever its parameters (a σ of exactly 0 still consumes its draws),
//! so the points of a sweep share their random numbers (common random numbers).
//!
//! The key is a SplitMix64 chain over the run's seed, the trial index, the purpose's tag
//! and its indices; the stream is a xoshiro256++ generator seeded with it (portable and
//! reproducible: `rand` documents its output as stable).

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

/// The generator of every stream.
pub type StreamRng = Xoshiro256PlusPlus;

/// One SplitMix64 step: a bijective mix of `z`.
#[inline]
fn mix(z: u64) -> u64 {
    let mut z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The key of `parts` under `base`.
#[inline]
fn key(base: u64, parts: &[u64]) -> u64 {
    parts.iter().fold(base, |h, &p| mix(h ^ mix(p)))
}

/// A stable 64-bit key of a name (FNV-1a), for purposes keyed by a name.
pub fn name_key(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

const ROBOT: u64 = 1;
const CALIBRATION: u64 = 2;
const TOUCH: u64 = 3;
const ALIGNMENT: u64 = 4;
const VERIFICATION: u64 = 5;
const IDENTIFICATION_STATION: u64 = 6;
const KNOWN_DISTANCE: u64 = 7;
const PLACEMENT: u64 = 8;
const LOCATE: u64 = 9;

/// The streams of one trial of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialStreams {
    key: u64,
}

impl TrialStreams {
    /// The streams of trial `trial` of a run with seed `seed`.
    pub fn new(seed: u64, trial: u64) -> Self {
        TrialStreams {
            key: key(mix(seed), &[trial]),
        }
    }

    /// The stream that draws the trial's true robot (its kinematic errors).
    pub fn robot(&self) -> StreamRng {
        StreamRng::seed_from_u64(key(self.key, &[ROBOT]))
    }

    /// The stream that draws where the trial's true sphere is placed
    /// (`sphere.placement_uncertainty_mm`).
    pub fn placement(&self) -> StreamRng {
        StreamRng::seed_from_u64(key(self.key, &[PLACEMENT]))
    }

    /// The streams of calibration `repeat` (0-based) of the trial.
    pub fn calibration(&self, repeat: usize) -> CalibrationStreams {
        CalibrationStreams {
            key: key(self.key, &[CALIBRATION, repeat as u64]),
        }
    }

    /// The streams of the verification of the calibration by method `method` (its
    /// name, e.g. `joint:free-radius`) of stylus `stylus` (index into the tool). Its
    /// touches are keyed as [`CalibrationStreams::touch`]`(measurement, group, touch)`.
    pub fn verification(&self, method: &str, stylus: usize) -> CalibrationStreams {
        CalibrationStreams {
            key: key(self.key, &[VERIFICATION, name_key(method), stylus as u64]),
        }
    }

    /// The streams of the touches at station `station` (index into the identification
    /// plan's stations) in identification `repeat` (0-based) of the trial.
    pub fn identification_station(&self, repeat: usize, station: usize) -> CalibrationStreams {
        CalibrationStreams {
            key: key(
                self.key,
                &[IDENTIFICATION_STATION, repeat as u64, station as u64],
            ),
        }
    }

    /// The stream that draws the certificate error of known distance `pair` (index into
    /// the plan's known distances) in identification `repeat`.
    pub fn known_distance(&self, repeat: usize, pair: usize) -> StreamRng {
        StreamRng::seed_from_u64(key(self.key, &[KNOWN_DISTANCE, repeat as u64, pair as u64]))
    }
}

/// The streams of one simulated calibration (or one verification): one per touch and
/// one per pin alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CalibrationStreams {
    key: u64,
}

impl CalibrationStreams {
    /// Streams of a calibration outside any study (a simulated log, a test): keyed by
    /// `seed` alone.
    pub fn from_seed(seed: u64) -> Self {
        TrialStreams::new(seed, 0).calibration(0)
    }

    /// The stream of touch `touch` of group `group` (0-based) by stylus `stylus` (index
    /// into the tool).
    pub fn touch(&self, stylus: usize, group: usize, touch: usize) -> StreamRng {
        self.group(stylus, group).touch(touch)
    }

    /// The streams of the touches of group `group` by stylus `stylus`.
    pub fn group(&self, stylus: usize, group: usize) -> GroupStreams {
        GroupStreams {
            key: key(self.key, &[TOUCH, stylus as u64, group as u64]),
        }
    }

    /// The streams of the locating touches of stylus `stylus` (the locating stage before
    /// its groups).
    pub fn locate(&self, stylus: usize) -> GroupStreams {
        GroupStreams {
            key: key(self.key, &[LOCATE, stylus as u64]),
        }
    }

    /// The stream of the pin alignment of stylus `stylus` at group `group`'s orientation.
    pub fn alignment(&self, stylus: usize, group: usize) -> StreamRng {
        StreamRng::seed_from_u64(key(self.key, &[ALIGNMENT, stylus as u64, group as u64]))
    }
}

/// The streams of one group's touches ([`CalibrationStreams::group`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroupStreams {
    key: u64,
}

impl GroupStreams {
    /// The stream of touch `touch` (0-based) of the group: the same as
    /// [`CalibrationStreams::touch`] gives for it.
    pub fn touch(&self, touch: usize) -> StreamRng {
        StreamRng::seed_from_u64(key(self.key, &[touch as u64]))
    }
}
