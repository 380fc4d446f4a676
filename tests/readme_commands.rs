//! The README's commands run as written. Every line of every ```sh block of
//! README.md is run in order, by `sh`, in a scratch copy of the checkout's
//! committed inputs and results (problems/, results/), with `kinshape` on
//! PATH being this build's binary; `cargo run --release --` stands for the
//! same binary. Two lines are not run, because this test is what they do:
//! `cargo test` (the suite itself) and `cargo install --path .` (which puts
//! this same binary on PATH). Any other line must be a kinshape command, so
//! the README cannot show a command this test skips.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// The command lines of the README's sh blocks, continuation lines joined,
/// blank lines and comment lines dropped.
fn readme_commands(readme: &str) -> Vec<String> {
    let mut commands = Vec::new();
    let mut in_block = false;
    let mut pending = String::new();
    for line in readme.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with("```") {
            in_block = !in_block && trimmed == "```sh";
            continue;
        }
        if !in_block || trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        if let Some(head) = trimmed.strip_suffix('\\') {
            pending.push_str(head.trim_end());
            pending.push(' ');
            continue;
        }
        pending.push_str(trimmed);
        commands.push(std::mem::take(&mut pending));
    }
    commands
}

#[test]
fn every_command_in_the_readme_runs_as_written() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let commands = readme_commands(&readme);
    assert!(commands.len() >= 15, "{} commands found", commands.len());
    let scratch =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    for dir in ["problems", "results"] {
        copy_tree(&root().join(dir), &scratch.join(dir));
    }
    let bin = Path::new(env!("CARGO_BIN_EXE_kinshape"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for command in &commands {
        let line = match command.split_whitespace().collect::<Vec<_>>().as_slice() {
            ["cargo", "test", ..] | ["cargo", "install", "--path", ".", ..] => continue,
            ["cargo", "run", "--release", "--", ..] => {
                command.replacen("cargo run --release --", "kinshape", 1)
            }
            ["kinshape", ..] => command.clone(),
            _ => panic!("README command not covered by this test: {command}"),
        };
        let out = Command::new("sh")
            .arg("-c")
            .arg(&line)
            .current_dir(&scratch)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README command failed: {command}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 14, "ran {ran} commands");
    let _ = std::fs::remove_dir_all(&scratch);
}

#[test]
fn the_parser_finds_commands_and_joins_continuations() {
    let text = "intro\n```sh\n# comment\nkinshape a \\\n  --b\n\nkinshape c   # note\n```\n```json\nkinshape not\n```\n";
    assert_eq!(
        readme_commands(text),
        vec![
            "kinshape a --b".to_string(),
            "kinshape c   # note".to_string()
        ]
    );
}
