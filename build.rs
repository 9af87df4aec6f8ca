//! Records the git commit the binary is built from (for `manifest.json`): the commit
//! hash, and whether the working tree differed from it. "unknown" outside a git checkout.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = match git(&["status", "--porcelain", "--untracked-files=no"]) {
        Some(s) => (!s.is_empty()).to_string(),
        None => "unknown".into(),
    };
    println!("cargo:rustc-env=RAILSWEEP_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=RAILSWEEP_GIT_DIRTY={dirty}");
    // Re-run when the commit or the sources change (the dirty flag depends on both).
    for path in [
        ".git/HEAD",
        ".git/index",
        "src",
        "shaders",
        "Cargo.toml",
        "build.rs",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
    if let Some(head) = git(&["symbolic-ref", "-q", "HEAD"]) {
        println!("cargo:rerun-if-changed=.git/{head}");
    }
}
