//! Records the git commit so reports and `ppmlab --version` can name it.
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// What the binary is built from.
const INPUTS: [&str; 6] = [
    "src",
    "kernels",
    "clustering",
    "build.rs",
    "Cargo.toml",
    "Cargo.lock",
];

fn main() {
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Dirty: the binary's inputs differ from the commit (documents and tests do not count).
    let mut status = vec!["status", "--porcelain", "--untracked-files=no", "--"];
    status.extend(INPUTS);
    let dirty = git(&status).is_some_and(|s| !s.is_empty());
    println!(
        "cargo:rustc-env=PPMLAB_COMMIT={commit}{}",
        if dirty { "-dirty" } else { "" }
    );
    // Rerun when HEAD moves (checkout, or a commit on the current branch) or the index changes,
    // and when one of its inputs changes, so that the dirty mark follows them: without these a
    // binary rebuilt after an edit kept the clean label of the last commit it was built at.
    // `--git-path` finds these files in a worktree too, where .git is a file.
    for path in INPUTS {
        println!("cargo:rerun-if-changed={path}");
    }
    let mut watch = vec!["HEAD".to_string(), "index".into(), "packed-refs".into()];
    watch.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for name in watch {
        if let Some(p) = git(&["rev-parse", "--git-path", &name]) {
            if std::path::Path::new(&p).exists() {
                println!("cargo:rerun-if-changed={p}");
            }
        }
    }
}
