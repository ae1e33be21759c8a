//! Records the git commit the binary is built from (`KERF_COMMIT`), so every recording,
//! results record and study row says which code made it: "<12 hex digits>", with
//! "-modified" when tracked files differed from that commit at build time, or "unknown"
//! outside a git checkout (a source archive).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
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
