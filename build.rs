//! Records the git commit the binary is built from (`KERF_COMMIT`), so every recording,
//! results record and study row says which code made it: "<12 hex digits>", with
//! "-modified" when tracked files differed from that commit at build time, or "unknown"
//! outside a git checkout (a source archive).
//!
//! Also the physics fingerprint (`KERF_PHYSICS`): a hash of the source files that decide a
//! run's numbers (the systems crate, scene expansion, meshes, measurements, the
//! simulation driver) with comments and whitespace removed. A study keeps a finished case
//! only while its fingerprint is the build's: a change to the physics code reruns it, a
//! change to comments, formatting, docs, the CLI or the recorder does not.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The source folders and files whose code decides a run's figures: the step (the systems
/// crate), what a scene spawns (schema defaults, the AWJ case's expansion, spawning,
/// meshes), the measurements and stop rules, and the whole-model scaling of part models.
/// Not the parser, the validation, the CLI, the recorder or the plots. Keep in step with
/// docs/cluster.md ("Which results are kept").
const PHYSICS_SOURCES: [&str; 8] = [
    "systems",
    "src/scene/awj.rs",
    "src/scene/schema.rs",
    "src/scene/spawn.rs",
    "src/mesh",
    "src/measure",
    "src/record/whole_model.rs",
    "src/sim.rs",
];

fn rust_files(path: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    if path.is_dir() {
        let Ok(entries) = std::fs::read_dir(path) else {
            return;
        };
        for entry in entries.flatten() {
            rust_files(&entry.path(), out);
        }
    } else if path.extension().is_some_and(|e| e == "rs") {
        out.push(path.to_path_buf());
    }
}

/// The code of a Rust source without its line comments (doc comments included), without
/// whitespace and without its unit tests (a top-level `#[cfg(test)] mod tests` and all
/// after it), so rewording a comment, reformatting or editing a test changes nothing. (A
/// `//` inside a string literal also ends the line's code here: that only makes the
/// fingerprint blind to the rest of such a string, a message text.)
fn code_only(source: &str) -> String {
    let code = match source.find("\n#[cfg(test)]\nmod tests") {
        Some(at) => &source[..at],
        None => source,
    };
    code.lines()
        .map(|line| line.split("//").next().unwrap_or_default())
        .flat_map(|code| code.chars().filter(|c| !c.is_whitespace()))
        .collect()
}

/// FNV-1a, 64 bit: small, stable across Rust versions (std's hasher is not).
fn fnv1a(bytes: &[u8], mut hash: u64) -> u64 {
    for b in bytes {
        hash ^= u64::from(*b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

fn physics_fingerprint() -> String {
    let mut files = Vec::new();
    for p in PHYSICS_SOURCES {
        rust_files(std::path::Path::new(p), &mut files);
    }
    files.sort();
    let mut hash = 0xcbf2_9ce4_8422_2325;
    for f in &files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        // The path too, with '/' separators: a file's code moved elsewhere counts as a change.
        let name = f.to_string_lossy().replace('\\', "/");
        hash = fnv1a(name.as_bytes(), hash);
        hash = fnv1a(code_only(&text).as_bytes(), hash);
    }
    format!("{hash:016x}")
}

fn main() {
    println!("cargo:rustc-env=KERF_PHYSICS={}", physics_fingerprint());
    let commit = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(hash) if !hash.is_empty() => {
            let modified = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if modified {
                format!("{hash}-modified")
            } else {
                hash
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=KERF_COMMIT={commit}");
    // A new commit, a staged change, or an edited source file: the flag is found again.
    // (Only paths that exist: cargo reruns a build script whose watched path is missing on
    // every build, which would recompile the crate each time outside a checkout.)
    for path in [
        ".git/HEAD",
        ".git/index",
        ".git/refs",
        "src",
        "systems",
        "Cargo.toml",
    ] {
        if std::path::Path::new(path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
}
