//! The deterministic train/test split, by whole clip, stratified by (content, style).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Split {
    Train,
    Test,
}

/// FNV-1a, 64 bit: a stable hash for names and cache keys (the same on every machine and
/// Rust version, unlike `std`'s hasher).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100000001b3))
}

/// Assigns each clip to train or test. Within each (content, style) group the clips are ordered
/// by a hash of their name and the first `round(fraction · n)` (at least one) go to test; a group
/// with a single clip stays in train. The choice depends only on the names, so adding a clip to one
/// group never moves clips of another.
pub fn stratified_split(keys: &[(String, usize, usize)], test_fraction: f64) -> Vec<Split> {
    let mut groups: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for (i, (_, c, s)) in keys.iter().enumerate() {
        groups.entry((*c, *s)).or_default().push(i);
    }
    let mut out = vec![Split::Train; keys.len()];
    for members in groups.values_mut() {
        if members.len() < 2 {
            continue;
        }
        members.sort_by_key(|&i| (fnv1a(keys[i].0.as_bytes()), keys[i].0.clone()));
        let k = ((test_fraction * members.len() as f64).round() as usize).clamp(1, members.len() - 1);
        for &i in &members[..k] {
            out[i] = Split::Test;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(spec: &[(usize, usize, usize)]) -> Vec<(String, usize, usize)> {
        spec.iter().flat_map(|&(c, s, n)| (0..n).map(move |i| (format!("clip_{c}_{s}_{i:03}"), c, s))).collect()
    }

    #[test]
    fn split_is_stratified_deterministic_and_keeps_singletons_in_train() {
        let k = keys(&[(0, 0, 1), (0, 1, 2), (1, 0, 30)]);
        let a = stratified_split(&k, 0.1);
        assert_eq!(a, stratified_split(&k, 0.1));
        assert_eq!(a[0], Split::Train);
        assert_eq!(a[1..3].iter().filter(|s| **s == Split::Test).count(), 1);
        assert_eq!(a[3..].iter().filter(|s| **s == Split::Test).count(), 3);
        // Order of input does not matter.
        let mut rev = k.clone();
        rev.reverse();
        let b = stratified_split(&rev, 0.1);
        let by_name = |keys: &[(String, usize, usize)], s: &[Split]| {
            let mut v: Vec<(String, Split)> = keys.iter().map(|k| k.0.clone()).zip(s.iter().copied()).collect();
            v.sort_by(|x, y| x.0.cmp(&y.0));
            v
        };
        assert_eq!(by_name(&k, &a), by_name(&rev, &b));
    }

    #[test]
    fn fnv_matches_reference_values() {
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
    }
}
