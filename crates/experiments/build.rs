//! Stamps the binary with the commit it was built from, for every run result to record.

use std::process::Command;

fn git(args: &[&str]) -> Option<std::process::Output> {
    Command::new("git").args(args).output().ok()
}

fn main() {
    let commit = git(&["rev-parse", "--short=12", "HEAD"])
        .filter(|out| out.status.success())
        .map(|out| String::from_utf8_lossy(&out.stdout).trim().to_string());
    // `git diff` compares contents and, unlike `git status`, never rewrites the index (which
    // would rerun this script on every build).
    let dirty =
        git(&["diff", "--quiet", "HEAD", "--"]).is_some_and(|out| out.status.code() == Some(1));
    let stamp = match commit {
        Some(commit) if dirty => format!("{commit}-dirty"),
        Some(commit) => commit,
        None => "unknown".to_string(),
    };
    println!("cargo:rustc-env=BLINDGRASP_COMMIT={stamp}");
    if let Some(out) = git(&["rev-parse", "--git-dir"]).filter(|out| out.status.success()) {
        let dir = String::from_utf8_lossy(&out.stdout).trim().to_string();
        for path in ["HEAD", "index", "refs/heads", "packed-refs"] {
            println!("cargo:rerun-if-changed={dir}/{path}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
