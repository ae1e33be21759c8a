//! Mutation fuzzing of the inputs kerf reads: every shipped scene and a fresh recording,
//! changed at random (bytes, tokens, numbers), must be either accepted or refused with a
//! located message; never a panic. The generator is seeded, so a failure names the seed,
//! the file and the mutated text, and reruns the same. (Aborts, a stack overflow or a failed
//! allocation, would end the test binary itself: that is a failure too.)

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use kerf::record::reader::RunFile;
use kerf::scene::SceneFile;

use crate::common::*;

/// xorshift64*: a small, seeded generator (Vigna 2016); the tests need repeatable variety,
/// not statistical quality.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values a number in a scene may be replaced with: the edges of f64 and of physics.
const NASTY_NUMBERS: [&str; 16] = [
    "0.0",
    "-0.0",
    "-1.0",
    "1e308",
    "-1e308",
    "1e-308",
    "NaN",
    "inf",
    "-inf",
    "1e-12",
    "1e12",
    "0",
    "18446744073709551616",
    "-9223372036854775809",
    "1e-3",
    "\"text\"",
];

/// Tokens a mutation may insert.
const NASTY_TOKENS: [&str; 14] = [
    "(", ")", "[", "]", "{", "}", ",", ":", "\"", "/*", "//", "Some(", "None", "r#\"",
];

/// Byte offsets where tokens start (a token: a run of identifier characters, a number, or
/// one punctuation byte).
fn token_starts(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'-';
        if word(b[i]) {
            while i < b.len() && (word(b[i]) || (b[i] == b'+' && b[i - 1] == b'e')) {
                i += 1;
            }
        } else {
            // One character (all its UTF-8 bytes: the scenes' comments hold a few).
            i += 1;
            while i < b.len() && (b[i] & 0xc0) == 0x80 {
                i += 1;
            }
        }
        out.push((start, i));
    }
    out
}

fn is_number(t: &str) -> bool {
    t.parse::<f64>().is_ok()
}

/// One random change of `src`.
fn mutate(src: &str, rng: &mut Rng) -> String {
    let tokens = token_starts(src);
    let mut s = src.to_string();
    if tokens.is_empty() {
        // An earlier mutation cut the text to nothing (or to whitespace): nothing to change.
        return s;
    }
    match rng.below(6) {
        // A number replaced by an edge value.
        0 | 1 => {
            let numbers: Vec<&(usize, usize)> = tokens
                .iter()
                .filter(|(a, b)| is_number(&src[*a..*b]))
                .collect();
            if let Some(&&(a, b)) = numbers.get(rng.below(numbers.len())) {
                let v = NASTY_NUMBERS[rng.below(NASTY_NUMBERS.len())];
                s.replace_range(a..b, v);
            }
        }
        // A token deleted.
        2 => {
            if let Some(&(a, b)) = tokens.get(rng.below(tokens.len())) {
                s.replace_range(a..b, "");
            }
        }
        // A token inserted.
        3 => {
            if let Some(&(a, _)) = tokens.get(rng.below(tokens.len())) {
                s.insert_str(a, NASTY_TOKENS[rng.below(NASTY_TOKENS.len())]);
            }
        }
        // A token copied elsewhere.
        4 => {
            let (a, b) = tokens[rng.below(tokens.len())];
            let (at, _) = tokens[rng.below(tokens.len())];
            let t = src[a..b].to_string();
            s.insert_str(at, &t);
        }
        // Bytes: one flipped, or the text cut short.
        _ => {
            let mut bytes = s.into_bytes();
            if rng.below(2) == 0 && !bytes.is_empty() {
                let i = rng.below(bytes.len());
                bytes[i] ^= 1 << rng.below(8);
            } else {
                bytes.truncate(rng.below(bytes.len()));
            }
            s = String::from_utf8_lossy(&bytes).into_owned();
        }
    }
    s
}

fn ron_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            ron_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "ron") {
            out.push(p);
        }
    }
}

/// The first line of a refusal: `file:line:col: field: message`, line and column >= 1.
fn assert_located(file: &Path, first: &str, context: &str) {
    let name = file.display().to_string();
    let rest = first
        .strip_prefix(&format!("{name}:"))
        .unwrap_or_else(|| panic!("{context}: refusal does not name the file: {first}"));
    let mut parts = rest.splitn(3, ':');
    let line: usize = parts.next().and_then(|l| l.parse().ok()).unwrap_or(0);
    let col: usize = parts.next().and_then(|c| c.parse().ok()).unwrap_or(0);
    assert!(
        line >= 1 && col >= 1,
        "{context}: refusal without a line and column: {first}"
    );
    assert!(
        parts.next().is_some_and(|m| m.len() > 3),
        "{context}: refusal without a message: {first}"
    );
}

/// 6,000 mutations spread over every shipped scene and study base: parsed, checked and (AWJ
/// cases) expanded in-process, as `kerf check` does before it spawns anything.
#[test]
fn mutated_scenes_are_accepted_or_refused_with_a_location_never_a_panic() {
    let mut files = Vec::new();
    ron_files(&repo().join("scenes"), &mut files);
    files.sort();
    // Studies are read by their own loader; their base cases are scenes here.
    files.retain(|f| {
        !std::fs::read_to_string(f)
            .unwrap()
            .lines()
            .any(|l| l.trim_start().starts_with("Study("))
    });
    assert!(files.len() >= 20, "{} scenes", files.len());
    let per_file = 6000 / files.len() + 1;
    let (mut accepted, mut refused) = (0, 0);
    for (fi, f) in files.iter().enumerate() {
        let source = std::fs::read_to_string(f).unwrap();
        for k in 0..per_file {
            let seed = 0x9e37_79b9_7f4a_7c15 ^ ((fi as u64) << 32 | k as u64);
            let mut rng = Rng(seed);
            let mut text = source.clone();
            for _ in 0..1 + rng.below(3) {
                text = mutate(&text, &mut rng);
            }
            let context = format!("{} seed {seed:#x}", f.display());
            let parsed = catch_unwind(AssertUnwindSafe(|| SceneFile::parse(f, text.clone())));
            match parsed {
                Err(_) => panic!("{context}: parsing panicked on\n{text}"),
                Ok(Ok(_)) => accepted += 1,
                Ok(Err(e)) => {
                    refused += 1;
                    let message = e.to_string();
                    let first = message.lines().next().unwrap_or_default();
                    assert_located(f, first, &format!("{context}, mutated text:\n{text}\n"));
                }
            }
        }
    }
    eprintln!(
        "{} mutated scenes: {accepted} accepted, {refused} refused with a location",
        accepted + refused
    );
    assert!(
        refused > accepted,
        "the mutations should mostly break the scenes"
    );
}

/// 1,000 mutations of a fresh recording (bytes flipped, runs overwritten, the file cut):
/// read or refused with the file named, never a panic.
#[test]
fn mutated_recordings_are_read_or_refused_never_a_panic() {
    let (_, _) = run(
        load_scene("validation/s1_bar_impact.ron", &[]),
        "fuzz_intact",
    );
    let path = out_path("fuzz_intact_copy");
    let intact = std::fs::read(
        std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join("kerf-tests")
            .join("fuzz_intact.mcap"),
    )
    .unwrap();
    let (mut read, mut refused) = (0, 0);
    for k in 0..1000u64 {
        let seed = 0x2545_f491_4f6c_dd1d ^ k;
        let mut rng = Rng(seed);
        let mut bytes = intact.clone();
        match rng.below(3) {
            0 => {
                for _ in 0..1 + rng.below(8) {
                    let i = rng.below(bytes.len());
                    bytes[i] ^= 1 << rng.below(8);
                }
            }
            1 => {
                let i = rng.below(bytes.len());
                let n = (1 + rng.below(256)).min(bytes.len() - i);
                let fill = rng.next() as u8;
                bytes[i..i + n].fill(fill);
            }
            _ => bytes.truncate(rng.below(bytes.len())),
        }
        std::fs::write(&path, &bytes).unwrap();
        let context = format!("recording seed {seed:#x}");
        match catch_unwind(AssertUnwindSafe(|| RunFile::open(&path))) {
            Err(_) => panic!("{context}: reading panicked"),
            Ok(Ok(_)) => read += 1,
            Ok(Err(e)) => {
                refused += 1;
                assert!(
                    e.to_string().starts_with(&path.display().to_string()),
                    "{context}: {e}"
                );
            }
        }
    }
    eprintln!("1000 mutated recordings: {read} read, {refused} refused");
}
