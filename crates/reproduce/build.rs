//! Stamps the binary with the commit it was built from, whether the tree was clean, and the compiler,
//! so that `orchestrate reproduce` can name the code its results come from even where no git runs
//! (the Docker image). ORCHESTRATE_COMMIT overrides the commit where the source has no .git (the
//! image's source build).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok().filter(|o| o.status.success())?;
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    // What the binary is made of: a change to any of them rebuilds it, and with it the stamp.
    // Paths are the repository's, from this crate's folder.
    for path in ["src", "crates", "templates", "scripts", "specs", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed=../../{path}");
    }
    println!("cargo:rerun-if-env-changed=ORCHESTRATE_COMMIT");
    let (commit, tree) = match std::env::var("ORCHESTRATE_COMMIT").ok().filter(|c| !c.is_empty()) {
        Some(commit) => (commit, "as given by ORCHESTRATE_COMMIT".to_string()),
        None => match git(&["rev-parse", "HEAD"]) {
            Some(commit) => {
                // A commit moves HEAD or its branch: the stamp follows.
                if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
                    println!("cargo:rerun-if-changed={dir}/HEAD");
                }
                if let Some(head) = git(&["rev-parse", "--symbolic-full-name", "HEAD"]).filter(|h| h != "HEAD")
                    && let Some(path) = git(&["rev-parse", "--git-path", &head])
                {
                    println!("cargo:rerun-if-changed={path}");
                }
                // Untracked files count: a file left beside the code may be read by it.
                let changed = git(&["status", "--porcelain", "--untracked-files=all", "--", ":/", ":!/results"])
                    .map(|s| s.lines().count());
                let tree = match changed {
                    Some(0) => "clean".to_string(),
                    Some(n) => format!("{n} uncommitted files"),
                    None => "unknown".to_string(),
                };
                (commit, tree)
            }
            None => ("unknown".to_string(), "no git repository".to_string()),
        },
    };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let rustc = Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    println!("cargo:rustc-env=ORCHESTRATE_BUILD_COMMIT={commit}");
    println!("cargo:rustc-env=ORCHESTRATE_BUILD_TREE={tree}");
    println!("cargo:rustc-env=ORCHESTRATE_BUILD_RUSTC={rustc}");
}
