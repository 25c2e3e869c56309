//! Byte mutations of valid seed files, for the parser fuzz tests of every crate: a proptest
//! strategy of edits (bit flips, bytes set, inserted, deleted or repeated, format tokens
//! inserted, cuts), the function that applies them, and the shared proptest settings.
//!
//! ```
//! use proptest::strategy::{Strategy, ValueTree};
//! use proptest::test_runner::TestRunner;
//! let mut runner = TestRunner::deterministic();
//! let seed = b"[cam_0]\nname = \"A\"\n";
//! let edits: Vec<_> = (0..4)
//!     .map(|_| mutate::mutation().new_tree(&mut runner).unwrap().current())
//!     .collect();
//! let mutated = mutate::mutate(seed, &edits, &[b"]]", b"1e309"]);
//! assert_ne!(mutated, seed.to_vec());
//! assert_eq!(mutate::mutate(seed, &[], &[]), seed.to_vec());
//! ```

#![warn(missing_docs)]

use proptest::prelude::*;
use proptest::sample::Index;

/// One edit of a seed file.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// XOR one byte with a one-bit mask.
    Flip(Index, u8),
    /// Overwrite one byte.
    Set(Index, u8),
    /// Insert bytes.
    Insert(Index, Vec<u8>),
    /// Insert a token of the format (a delimiter, a keyword, an extreme number).
    Token(Index, Index),
    /// Delete up to n bytes.
    Delete(Index, usize),
    /// Repeat up to n bytes in place.
    Duplicate(Index, usize),
    /// Cut the file.
    Truncate(Index),
}

/// A random edit: flips and token insertions most often, cuts least.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (any::<Index>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip(at, 1 << bit)),
        2 => (any::<Index>(), any::<u8>()).prop_map(|(at, b)| Mutation::Set(at, b)),
        1 => (any::<Index>(), proptest::collection::vec(any::<u8>(), 1..6))
            .prop_map(|(at, bytes)| Mutation::Insert(at, bytes)),
        3 => (any::<Index>(), any::<Index>()).prop_map(|(at, token)| Mutation::Token(at, token)),
        2 => (any::<Index>(), 1usize..64).prop_map(|(at, n)| Mutation::Delete(at, n)),
        1 => (any::<Index>(), 1usize..64).prop_map(|(at, n)| Mutation::Duplicate(at, n)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
    ]
}

/// `seed` with `mutations` applied in order (`tokens`: what `Token` inserts).
pub fn mutate(seed: &[u8], mutations: &[Mutation], tokens: &[&[u8]]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for m in mutations {
        let len = bytes.len();
        let at = |i: &Index| if len == 0 { 0 } else { i.index(len) };
        match m {
            Mutation::Flip(i, mask) if len > 0 => bytes[at(i)] ^= mask,
            Mutation::Set(i, b) if len > 0 => bytes[at(i)] = *b,
            Mutation::Insert(i, new) => {
                let p = at(i);
                bytes.splice(p..p, new.iter().copied());
            }
            Mutation::Token(i, t) if !tokens.is_empty() => {
                let p = at(i);
                bytes.splice(p..p, tokens[t.index(tokens.len())].iter().copied());
            }
            Mutation::Delete(i, n) if len > 0 => {
                let p = at(i);
                bytes.drain(p..(p + n).min(len));
            }
            Mutation::Duplicate(i, n) if len > 0 => {
                let p = at(i);
                let copy: Vec<u8> = bytes[p..(p + n).min(len)].to_vec();
                bytes.splice(p..p, copy);
            }
            Mutation::Truncate(i) => bytes.truncate(at(i)),
            _ => {}
        }
    }
    bytes
}

/// The run's settings: `PROPTEST_CASES` cases (256 by default; `tools/fuzz_long.sh` sets
/// more), no regression files written into the source tree (a failure prints its input).
pub fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}
