//! The README's examples run as tests, so a stale example fails CI.
//!
//! Every fenced block marked `console` is run, top to bottom, in one scratch directory in which
//! `crates/` and `examples/` of the repository are visible (symlinks) and `torso` is the binary
//! under test; `$E` is the example study data. A line `$ command` (continued by a trailing `\`)
//! runs through `bash` with stderr merged into stdout; the lines after it, up to the next
//! command, are its expected output. In expected output `...` alone on a line matches any number
//! of lines, and `...` inside a line matches any text. An expected line starting with `error:`
//! means the command must fail; otherwise it must succeed. Blocks marked `sh` are not run (they
//! show commands with long or machine-dependent output).
//!
//! Written here rather than with a snapshot crate because the examples use pipes and
//! redirections (`| torso map`, `> torso.toml`), which need a shell.

use std::path::Path;
use std::process::Command;

struct Example {
    line: usize,
    command: String,
    expected: Vec<String>,
}

fn examples(readme: &str) -> Vec<Example> {
    let mut out: Vec<Example> = Vec::new();
    let mut in_console = false;
    // The last command still continues on the next line (a trailing `\`).
    let mut continues = false;
    for (i, raw) in readme.lines().enumerate() {
        let line = raw.trim_end();
        if let Some(info) = line.strip_prefix("```") {
            in_console = !in_console && info.trim() == "console";
            continues = false;
            continue;
        }
        if !in_console {
            continue;
        }
        if continues && let Some(last) = out.last_mut() {
            last.command.pop();
            last.command.push_str(line);
            continues = line.ends_with('\\');
        } else if let Some(cmd) = line.strip_prefix("$ ") {
            out.push(Example {
                line: i + 1,
                command: cmd.to_string(),
                expected: Vec::new(),
            });
            continues = cmd.ends_with('\\');
        } else if let Some(last) = out.last_mut() {
            last.expected.push(line.to_string());
        }
    }
    out
}

/// `pattern` with `...` as a wildcard matches `text`.
fn line_matches(pattern: &str, text: &str) -> bool {
    let parts: Vec<&str> = pattern.split("...").collect();
    if parts.len() == 1 {
        return pattern == text;
    }
    let mut rest = text;
    for (k, part) in parts.iter().enumerate() {
        if k == 0 {
            let Some(r) = rest.strip_prefix(part) else {
                return false;
            };
            rest = r;
        } else if k == parts.len() - 1 {
            return rest.ends_with(part);
        } else {
            let Some(at) = rest.find(part) else {
                return false;
            };
            rest = &rest[at + part.len()..];
        }
    }
    true
}

fn output_matches(expected: &[String], actual: &[&str]) -> bool {
    match expected.split_first() {
        None => actual.is_empty(),
        Some((first, rest)) if first.trim() == "..." => {
            (0..=actual.len()).any(|skip| output_matches(rest, &actual[skip..]))
        }
        Some((first, rest)) => actual
            .split_first()
            .is_some_and(|(a, more)| line_matches(first, a) && output_matches(rest, more)),
    }
}

#[test]
fn readme_examples_hold() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let examples = examples(&readme);
    assert!(
        examples.len() >= 5,
        "only {} examples found",
        examples.len()
    );
    let dir = tempfile::tempdir().expect("scratch dir");
    for name in ["crates", "examples", "scripts"] {
        std::os::unix::fs::symlink(root.join(name), dir.path().join(name)).expect("symlink");
    }
    let bin = Path::new(env!("CARGO_BIN_EXE_torso"));
    let path = format!(
        "{}:{}",
        bin.parent().expect("bin dir").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut failures = Vec::new();
    for ex in &examples {
        let out = Command::new("bash")
            .arg("-c")
            .arg(format!("set -o pipefail; {} 2>&1", ex.command))
            .current_dir(dir.path())
            .env("PATH", &path)
            .env("E", root.join("crates/torso-eval/examples-data"))
            .env("COLUMNS", "100")
            .output()
            .expect("bash");
        let text = String::from_utf8_lossy(&out.stdout);
        let actual: Vec<&str> = text.lines().map(str::trim_end).collect();
        let expected: Vec<String> = ex
            .expected
            .iter()
            .map(|l| l.trim_end().to_string())
            .collect();
        let should_fail = expected.iter().any(|l| l.starts_with("error:"));
        let ok_status = out.status.success() != should_fail;
        if !ok_status || !output_matches(&expected, &actual) {
            failures.push(format!(
                "README.md line {}: $ {}\n--- expected ({})\n{}\n--- got ({})\n{}",
                ex.line,
                ex.command,
                if should_fail { "failure" } else { "success" },
                expected.join("\n"),
                out.status,
                text
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_matcher_is_strict_where_it_should_be() {
    assert!(line_matches("a...c", "abbbc"));
    assert!(!line_matches("a...c", "abbbd"));
    assert!(line_matches("x", "x"));
    assert!(!line_matches("x", "xy"));
    let e = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert!(output_matches(
        &e(&["a", "...", "d"]),
        &["a", "b", "c", "d"]
    ));
    assert!(!output_matches(&e(&["a", "d"]), &["a", "b", "d"]));
    assert!(!output_matches(&e(&["a"]), &["a", "b"]));
    let ex = examples("```console\n$ one \\\n  two\nout\n$ three\n```\n```sh\n$ no\n```\n");
    assert_eq!(ex.len(), 2);
    assert_eq!(ex[0].command, "one   two");
    assert_eq!(ex[0].expected, vec!["out"]);
    assert!(ex[1].expected.is_empty());
}
