//! A fingerprint of what a run computed: the resolved scenario (every default written
//! out, [`Scenario::resolved_toml`]) and the seed. Shards of one run have the same
//! fingerprint; `merge` refuses shards whose fingerprints differ, so two scenarios that
//! share a name but not their content cannot be mixed.

use crate::scenario::Scenario;

/// The 64-bit FNV-1a hash of `bytes` (not cryptographic: it tells accidental
/// differences apart, which is all a merge needs).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// The fingerprint of `scenario` run with `seed`: `fnv1a64:` and 16 hex digits of the
/// hash of the resolved TOML followed by the seed.
pub fn scenario_hash(scenario: &Scenario, seed: u64) -> String {
    let text = format!("{}\n# run seed\n{seed}\n", scenario.resolved_toml());
    format!("fnv1a64:{:016x}", fnv1a64(text.as_bytes()))
}
