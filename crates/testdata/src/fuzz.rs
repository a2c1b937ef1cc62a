//! Structure-unaware mutation fuzzing on stable Rust, for the readers'
//! `fuzz_corpus` tests: the seed files of `fuzz/corpus/<target>/` (the
//! cargo-fuzz corpus, shared with the real fuzzers) mutated by random bit
//! flips, byte insertions and deletions, truncation, splicing of two seeds,
//! duplicated chunks, interesting 32-bit integers and, for text, numbers
//! replaced by huge, negative, NaN or malformed tokens.
//!
//! Runs are deterministic: [`config`] fixes proptest's seed, so a test run
//! checks the same inputs every time; `$CQHB_FUZZ_CASES` ([`CASES_ENV`])
//! raises (or lowers) the case count for a longer opt-in run.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};

/// Environment variable overriding the number of cases of every fuzz test.
pub const CASES_ENV: &str = "CQHB_FUZZ_CASES";

/// The longest one reader call may take on a mutated seed (seeds are under
/// 4 KB, so anything near this is a hang or a quadratic blow-up).
pub const TIME_LIMIT: Duration = Duration::from_secs(1);

/// The seed files of the cargo-fuzz target `target`, sorted by name, as
/// `(file name, bytes)`; read once per test process (cases share them).
///
/// # Panics
/// When the folder is missing or empty (a corpus is promised for every target).
pub fn corpus(target: &str) -> Arc<Vec<(String, Vec<u8>)>> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<Seeds>>>> = OnceLock::new();
    let mut cache = CACHE
        .get_or_init(Mutex::default)
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    Arc::clone(
        cache
            .entry(target.to_string())
            .or_insert_with(|| Arc::new(read_corpus(target))),
    )
}

type Seeds = Vec<(String, Vec<u8>)>;

fn read_corpus(target: &str) -> Seeds {
    let dir = corpus_dir(target);
    let mut out: Seeds = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| {
            let path = entry
                .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
                .path();
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let name = path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            (name, bytes)
        })
        .collect();
    out.sort();
    assert!(!out.is_empty(), "{} holds no seed", dir.display());
    out
}

/// `fuzz/corpus/<target>` of this workspace.
pub fn corpus_dir(target: &str) -> PathBuf {
    crate::workspace_root().join("fuzz/corpus").join(target)
}

/// `default_cases` cases (or `$CQHB_FUZZ_CASES`) from a fixed seed; a
/// failure is recorded in `proptest-regressions/fuzz_corpus.txt` of the
/// crate under test and replayed first.
pub fn config(default_cases: u32) -> Config {
    let cases = std::env::var(CASES_ENV)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default_cases);
    Config {
        rng_seed: RngSeed::Fixed(0x00f0_22ed_c0ff_ee15),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/fuzz_corpus.txt",
        ))),
        // Shrinking a failure of a slow input could take long; a few
        // hundred steps already give a short reproducer.
        max_shrink_iters: 512,
        ..Config::with_cases(cases)
    }
}

/// One structure-unaware edit of a byte string. Positions are taken modulo
/// the current length, so every mutation applies to every input.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// Flip bit `.1 % 8` of byte `.0`.
    FlipBit(usize, u8),
    /// Overwrite byte `.0` with `.1`.
    SetByte(usize, u8),
    /// Insert these bytes at `.0`.
    Insert(usize, Vec<u8>),
    /// Delete up to `.1` bytes from `.0`.
    Delete(usize, usize),
    /// Keep only the first `.0` bytes.
    Truncate(usize),
    /// Insert, at `.0`, up to `.3` bytes of seed `.1` starting at `.2`.
    Splice(usize, usize, usize, usize),
    /// Copy up to `.1` bytes from `.0` and insert them at `.2`.
    Duplicate(usize, usize, usize),
    /// Write the little-endian 32-bit `.1` at `.0` (counts and offsets of
    /// binary formats).
    SetU32(usize, u32),
    /// Replace the `.0`-th number of the text (a run of digits, with its sign,
    /// point and exponent) by `.1`.
    Number(usize, &'static str),
}

/// Tokens a text reader must refuse or handle: overflowing, negative,
/// non-finite, subnormal, malformed.
pub const NUMBER_TOKENS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "1e309",
    "-1e309",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "99999999999999999999999",
    "1.",
    ".5e",
    "--1",
    "0x10",
    "",
];

/// 32-bit values that break binary counts and offsets.
const U32_VALUES: &[u32] = &[
    0,
    1,
    2,
    3,
    0x7f,
    0xff,
    0x8000,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_fffe,
    0xffff_ffff,
];

/// One to five random [`Mutation`]s.
pub fn arb_mutations() -> impl Strategy<Value = Vec<Mutation>> {
    let pos = any::<usize>();
    let m = prop_oneof![
        (pos, any::<u8>()).prop_map(|(i, b)| Mutation::FlipBit(i, b)),
        (pos, any::<u8>()).prop_map(|(i, b)| Mutation::SetByte(i, b)),
        (pos, b'0'..=b'9').prop_map(|(i, b)| Mutation::SetByte(i, b)),
        (pos, prop::collection::vec(any::<u8>(), 1..16)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        (pos, 1usize..64).prop_map(|(i, k)| Mutation::Delete(i, k)),
        pos.prop_map(Mutation::Truncate),
        (pos, pos, pos, 1usize..512).prop_map(|(a, s, f, k)| Mutation::Splice(a, s, f, k)),
        (pos, 1usize..256, pos).prop_map(|(f, k, a)| Mutation::Duplicate(f, k, a)),
        (pos, prop::sample::select(U32_VALUES)).prop_map(|(i, v)| Mutation::SetU32(i, v)),
        (0usize..64, prop::sample::select(NUMBER_TOKENS)).prop_map(|(k, t)| Mutation::Number(k, t)),
    ];
    prop::collection::vec(m, 1..6)
}

/// `bytes` after `muts`, in order; `seeds` are the splice sources.
pub fn apply(mut bytes: Vec<u8>, muts: &[Mutation], seeds: &[(String, Vec<u8>)]) -> Vec<u8> {
    for m in muts {
        let len = bytes.len();
        match m {
            Mutation::FlipBit(i, b) if len > 0 => bytes[i % len] ^= 1 << (b % 8),
            Mutation::SetByte(i, b) if len > 0 => bytes[i % len] = *b,
            Mutation::Insert(i, b) => {
                let i = i % (len + 1);
                bytes.splice(i..i, b.iter().copied());
            }
            Mutation::Delete(i, k) if len > 0 => {
                let i = i % len;
                bytes.drain(i..(i + k).min(len));
            }
            Mutation::Truncate(i) => bytes.truncate(i % (len + 1)),
            Mutation::Splice(at, s, from, k) if !seeds.is_empty() => {
                let other = &seeds[s % seeds.len()].1;
                let from = from % (other.len() + 1);
                let chunk = &other[from..(from + k).min(other.len())];
                let at = at % (len + 1);
                bytes.splice(at..at, chunk.iter().copied());
            }
            Mutation::Duplicate(from, k, at) if len > 0 => {
                let from = from % len;
                let chunk = bytes[from..(from + k).min(len)].to_vec();
                let at = at % (len + 1);
                bytes.splice(at..at, chunk);
            }
            Mutation::SetU32(i, v) if len >= 4 => {
                let i = i % (len - 3);
                bytes[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
            Mutation::Number(k, token) => {
                let numbers = number_spans(&bytes);
                if !numbers.is_empty() {
                    let (a, b) = numbers[k % numbers.len()];
                    bytes.splice(a..b, token.bytes());
                }
            }
            _ => {}
        }
    }
    bytes
}

/// Byte ranges of the numbers in `bytes`: a digit run with an optional
/// leading `-`/`+` and any `.`, `e`, `E`, sign and digits that follow.
fn number_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let start = if i > 0 && matches!(bytes[i - 1], b'-' | b'+') {
                i - 1
            } else {
                i
            };
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit()
                    || matches!(bytes[j], b'.' | b'e' | b'E')
                    || (matches!(bytes[j], b'-' | b'+') && matches!(bytes[j - 1], b'e' | b'E')))
            {
                j += 1;
            }
            out.push((start, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// Runs `read` on `input` and returns its result, panicking (with the
/// input's length, for the report) when the call takes longer than
/// [`TIME_LIMIT`].
pub fn timed<T>(what: &str, input: &[u8], read: impl FnOnce(&[u8]) -> T) -> T {
    let start = Instant::now();
    let out = read(input);
    let took = start.elapsed();
    assert!(
        took < TIME_LIMIT,
        "{what} took {took:?} on a {}-byte input (limit {TIME_LIMIT:?})",
        input.len()
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_spans_and_mutations() {
        let text = b"v 1.5e-3 -2 x7";
        assert_eq!(number_spans(text), vec![(2, 8), (9, 11), (13, 14)]);
        let seeds = vec![("a".to_string(), b"XYZ".to_vec())];
        let out = apply(text.to_vec(), &[Mutation::Number(1, "nan")], &seeds);
        assert_eq!(out, b"v 1.5e-3 nan x7");
        let out = apply(b"ab".to_vec(), &[Mutation::Splice(1, 0, 1, 9)], &seeds);
        assert_eq!(out, b"aYZb");
        let out = apply(b"abc".to_vec(), &[Mutation::Duplicate(1, 2, 0)], &seeds);
        assert_eq!(out, b"bcabc");
        // Every mutation applies to the empty input without panicking.
        for m in [
            Mutation::FlipBit(3, 1),
            Mutation::Delete(0, 4),
            Mutation::Duplicate(0, 1, 0),
            Mutation::SetU32(0, 7),
            Mutation::Truncate(5),
        ] {
            assert!(apply(Vec::new(), &[m], &seeds).is_empty());
        }
    }
}
