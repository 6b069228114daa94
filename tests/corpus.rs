//! The corpus of bad scripts (`tests/bad/*.arm`) and the good ones (`scripts/`, `examples/`,
//! and `tests/good/`, sound scripts that are easy to judge wrongly).
//!
//! A bad script marks each diagnostic it must produce with `# <- arm::code` on the line the
//! diagnostic's label points at (in the script or in a file it imports). The test asks for an
//! exact match: every marker is reported, and nothing unmarked is.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use armscript::diagnostic::render::{Style, render};
use armscript::lang::{Loaded, Loader, load};
use armscript::pipeline::run_loaded;
use armscript::robot::{Joints, Robot};
use armscript::state::ArmState;

use crate::common::{arm, code};

struct Fs;

impl Loader for Fs {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read(path).and_then(armscript::source::decode_io)
    }
}

fn scripts_in(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "arm"))
        .collect();
    files.sort();
    files
}

/// Elaborates, checks, plans and densely checks a script the way `arm check` does.
fn checked(path: &Path) -> (Loaded, Vec<armscript::diagnostic::Diagnostic>) {
    let robot = Robot::zju1();
    let loaded = load(path, &Fs, &robot).expect("the script exists");
    let outcome = run_loaded(
        &loaded,
        &robot,
        &ArmState::new(&loaded.mission.scene, Joints::zeros()),
    );
    let list = outcome.diagnostics.sorted().into_iter().cloned().collect();
    (loaded, list)
}

/// `(file, line, code)` of every `# <- code` marker in the files a run read.
fn markers(loaded: &Loaded) -> BTreeSet<(String, usize, String)> {
    let mut out = BTreeSet::new();
    for i in 0..loaded.sources.len() {
        let file = loaded.sources.file(armscript::source::FileId(i as u32));
        for (n, line) in file.text.lines().enumerate() {
            if let Some((_, codes)) = line.split_once("# <- ") {
                for code in codes.split_whitespace() {
                    out.insert((file.name(), n + 1, code.to_string()));
                }
            }
        }
    }
    out
}

#[test]
fn every_bad_script_reports_exactly_its_marked_diagnostics() {
    let cases = scripts_in("tests/bad");
    assert!(cases.len() >= 40, "only {} bad scripts", cases.len());
    let mut failures = Vec::new();
    let mut codes = BTreeSet::new();
    for path in &cases {
        let (loaded, diagnostics) = checked(path);
        let expected = markers(&loaded);
        assert!(
            !expected.is_empty(),
            "{} marks no diagnostic",
            path.display()
        );
        let actual: BTreeSet<(String, usize, String)> = diagnostics
            .iter()
            .map(|d| {
                let at = loaded.sources.location(d.primary.span);
                (at.file, at.line, d.code.as_str().to_string())
            })
            .collect();
        codes.extend(actual.iter().map(|(_, _, c)| c.clone()));
        if expected != actual {
            let missing: Vec<_> = expected.difference(&actual).collect();
            let unexpected: Vec<_> = actual.difference(&expected).collect();
            failures.push(format!(
                "{}:\n  missing {missing:?}\n  unexpected {unexpected:?}\n{}",
                path.display(),
                render(
                    &diagnostics.iter().collect::<Vec<_>>(),
                    &loaded.sources,
                    Style::Plain,
                    100
                )
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The corpus exercises every code a script can produce.
    for code in [
        "arm::syntax",
        "arm::unit",
        "arm::type",
        "arm::name",
        "arm::rebind",
        "arm::arity",
        "arm::recursion",
        "arm::import",
        "arm::range",
        "arm::option",
        "arm::scene",
        "arm::reach",
        "arm::limit",
        "arm::branch",
        "arm::fly",
        "arm::suction",
        "arm::unused",
        "arm::too-large",
        "arm::expect",
    ] {
        assert!(codes.contains(code), "no bad script produces {code}");
    }
}

#[test]
fn bad_script_reports_read_well() {
    insta::glob!("bad/*.arm", |path| {
        let relative = path
            .strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .expect("inside the crate");
        let (loaded, diagnostics) = checked(relative);
        let text = render(
            &diagnostics.iter().collect::<Vec<_>>(),
            &loaded.sources,
            Style::Plain,
            80,
        );
        insta::assert_snapshot!(text);
    });
}

/// Scenes that are easy to judge wrongly: blocks packed side by side, a lintel over a gap, a
/// pyramid, a block set down on an obstacle. Each passes with no finding at all.
#[test]
fn tricky_but_sound_scripts_give_no_finding() {
    let files = scripts_in("tests/good");
    assert!(files.len() >= 4, "{files:?}");
    for path in files {
        let (_, diagnostics) = checked(&path);
        let found: Vec<String> = diagnostics
            .iter()
            .map(|d| format!("{}: {}", d.code, d.message))
            .collect();
        assert!(found.is_empty(), "{}: {found:#?}", path.display());
    }
}

#[test]
fn every_script_and_example_passes_arm_check() {
    let mut files = scripts_in("scripts");
    files.extend(scripts_in("examples"));
    assert!(files.len() >= 10, "{files:?}");
    for path in files {
        let out = arm(&["check", path.to_str().expect("utf-8 path")]);
        assert_eq!(
            code(&out),
            0,
            "{}:\n{}",
            path.display(),
            String::from_utf8_lossy(&out.stdout)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(": ok"), "{text}");
        assert!(
            !text.contains('\u{1b}'),
            "colour escapes in piped output: {text}"
        );
    }
}
