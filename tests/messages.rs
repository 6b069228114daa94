//! How reports read when the text is odd: very long lines, line endings of other systems,
//! characters pasted from elsewhere. The corpus (`tests/bad/`) holds what fits in a small
//! file; these are the cases a file in the corpus cannot hold well.

use std::path::Path;

use armscript::diagnostic::Diagnostic;
use armscript::diagnostic::render::{Style, render, to_json};
use armscript::lang::{Loaded, MemoryLoader, load_source};
use armscript::robot::Robot;

/// Elaborates `text` as `main.arm` with `files` importable.
fn loaded(text: &str, files: &[(&str, &str)]) -> Loaded {
    let loader = files
        .iter()
        .fold(MemoryLoader::new(), |l, (path, text)| l.with(path, *text));
    load_source(Path::new("main.arm"), text, &loader, &Robot::zju1())
}

/// The report of `text` as `arm check` draws it, 80 columns wide.
fn report(l: &Loaded) -> String {
    let list: Vec<&Diagnostic> = l.diagnostics.sorted();
    render(&list, &l.sources, Style::Plain, 80)
}

#[test]
fn a_huge_line_is_cut_around_the_error_not_echoed() {
    let filler = "x".repeat(200_000);
    let text = format!("home\nwait 1s {filler} 2\nwait 2\n");
    let l = loaded(&text, &[]);
    let out = report(&l);
    assert!(
        out.len() < 3_000,
        "{} bytes:\n{}",
        out.len(),
        &out[..3_000.min(out.len())]
    );
    assert!(out.contains('…'), "{out}");
    // The place is the real one, in characters.
    assert!(out.contains("main.arm:2:9"), "{out}");
    assert!(out.contains("main.arm:3:6"), "{out}");
    for d in &l.diagnostics {
        let json = to_json(d, &l.sources);
        assert!(
            json.message.len() < 200 && json.help.len() < 300,
            "{json:?}"
        );
    }
}

#[test]
fn an_error_far_into_a_long_line_shows_the_place_itself() {
    let text = format!("let a = p({}0, 0, 0, 0, 0, 0 0)\n", "0 + ".repeat(100));
    let l = loaded(&text, &[]);
    let out = report(&l);
    let column = text.find("0 0)").unwrap_or(0) + 3;
    assert!(out.contains(&format!("main.arm:1:{column}")), "{out}");
    assert!(out.contains("0, 0, 0, 0 0)"), "{out}");
    assert!(out.lines().all(|line| line.chars().count() < 120), "{out}");
}

#[test]
fn carriage_returns_alone_end_lines_in_reports_and_json() {
    let l = loaded("home\rwait 1s\rwait 2\rhome\r", &[]);
    let out = report(&l);
    assert!(out.contains("main.arm:3:6"), "{out}");
    assert!(out.contains(" 3 │ wait 2\n"), "{out}");
    let d = l.diagnostics.iter().next().expect("one error");
    assert_eq!(to_json(d, &l.sources).line, 3);
}

#[test]
fn a_binary_file_given_to_arm_check_says_so() {
    let out = crate::common::arm(&["check", "tests/bad/lib/not_a_script.png"]);
    assert_eq!(crate::common::code(&out), 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("it holds binary data"), "{err}");
}
