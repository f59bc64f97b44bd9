//! Stamps the build with the commit it was made from (`bedload::BUILD`), so that a run file,
//! a checkpoint and a log say which build wrote them: a long run that moves between builds
//! must keep its bits, and a reader must be able to tell.

use std::path::Path;
use std::process::Command;

/// What goes into the binary: a change here makes another build.
const SOURCES: [&str; 5] = ["src", "systems", "Cargo.toml", "Cargo.lock", "build.rs"];

fn main() {
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "--short=12", "HEAD"]);
    // The sources differ from the commit (documents and untracked files do not count).
    let mut status = vec!["status", "--porcelain", "--untracked-files=no", "--"];
    status.extend(SOURCES);
    let modified = git(&status).is_some_and(|s| !s.is_empty());
    let stamp = match commit {
        Some(c) if modified => format!("{c}, modified"),
        Some(c) => c,
        None => "commit unknown".to_string(),
    };
    println!("cargo:rustc-env=BEDLOAD_COMMIT={stamp}");
    // Again when a source changes or the commit does; only paths that exist, since cargo
    // takes a missing one as changed at every build.
    let mut watched: Vec<String> = SOURCES.iter().map(|s| s.to_string()).collect();
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        watched.extend(["HEAD", "index", "refs/heads", "packed-refs"].map(|f| format!("{dir}/{f}")));
    }
    for path in watched.iter().filter(|p| Path::new(p).exists()) {
        println!("cargo:rerun-if-changed={path}");
    }
}
