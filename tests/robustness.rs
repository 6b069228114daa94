//! No input panics the parser, the elaborator, the checker or the renderer: random token soup,
//! arbitrary text, and real scripts mutated at random. Every diagnostic points inside its file.

use std::path::Path;

use armscript::diagnostic::render::{Style, render};
use armscript::lang::{MemoryLoader, load_source};
use armscript::pipeline::run_loaded;
use armscript::robot::{Joints, Robot};
use armscript::state::ArmState;
use proptest::prelude::*;

const TOKENS: &[&str] = &[
    "moveJ",
    "moveL",
    "home",
    "via",
    "speed",
    "accel",
    "in",
    "conf",
    "fly",
    "suction",
    "on",
    "off",
    "wait",
    "log",
    "let",
    "proc",
    "repeat",
    "for",
    "import",
    "table",
    "z",
    "obstacle",
    "box",
    "size",
    "block",
    "at",
    "expect",
    "within",
    "tool",
    "jerk",
    "joint",
    "linear",
    "p(",
    "j(",
    "above(",
    "offset(",
    "reltool(",
    "fk(",
    "top(",
    "(",
    ")",
    "{",
    "}",
    ",",
    "=",
    "+",
    "-",
    "*",
    "/",
    "..",
    "\"x\"",
    "\"",
    "#",
    "\n",
    "\n",
    "\n",
    "pi",
    "x",
    "A",
    "b1",
    "10mm",
    "2s",
    "300ms",
    "80%",
    "90deg",
    "1e3",
    "-5",
    "0",
    "360",
    "30mm/s",
    "60deg/s^2",
    "left",
    "up",
    "noflip",
    "ü",
    "\t",
    "1e308",
    "0.0",
    "\"lab5_scene.arm\"",
    "pick(",
    "carry(",
    // Characters pasted from elsewhere: reported by name, their lines left out.
    "\u{2212}",
    "\u{ff0c}",
    "\u{ff08}",
    "\u{3002}",
    "\u{a0}",
    "\u{201c}",
    "\0",
    "\r",
    "\r\n",
    "\u{2603}",
];

fn scripts() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in ["scripts", "examples"] {
        for entry in std::fs::read_dir(dir).expect("directory") {
            let path = entry.expect("entry").path();
            if path.extension().is_some_and(|e| e == "arm") {
                let text = std::fs::read_to_string(&path).expect("readable");
                out.push((path.display().to_string(), text));
            }
        }
    }
    out.sort();
    out
}

/// Parses, elaborates, checks, plans, densely checks and renders `text` as `arm check` does;
/// panics only if the product does.
fn run(text: &str) {
    let robot = Robot::zju1();
    let scene = std::fs::read_to_string("scripts/lab5_scene.arm").expect("the lab scene");
    let loader = MemoryLoader::new().with("scripts/lab5_scene.arm", scene);
    let loaded = load_source(Path::new("scripts/fuzz.arm"), text, &loader, &robot);
    let outcome = run_loaded(
        &loaded,
        &robot,
        &ArmState::new(&loaded.mission.scene, Joints::zeros()),
    );
    if let Some(trajectory) = &outcome.trajectory {
        // Whatever was planned samples to finite numbers everywhere.
        let end = trajectory.duration();
        for k in 0..=100 {
            let state = trajectory.sample(end * f64::from(k) / 100.0).state;
            assert!(
                state
                    .q
                    .iter()
                    .chain(&state.qd)
                    .chain(&state.qdd)
                    .all(|v| v.is_finite())
            );
        }
    }
    let all: Vec<_> = outcome.diagnostics.iter().collect();
    for d in &all {
        for span in std::iter::once(&d.primary.span).chain(d.secondary.iter().map(|l| &l.span)) {
            let file = loaded.sources.file(span.file);
            assert!(
                span.start <= span.end && span.end as usize <= file.text.len(),
                "{d:?}"
            );
        }
    }
    let _ = render(&all, &loaded.sources, Style::Plain, 80);
}

proptest! {
    // 256 cases each by default; set PROPTEST_CASES for a longer fuzzing run.

    #[test]
    fn random_token_soup_never_panics(tokens in prop::collection::vec(prop::sample::select(TOKENS), 0..80)) {
        run(&tokens.join(" "));
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        run(&text);
    }

    #[test]
    fn mutated_scripts_never_panic(
        which in any::<prop::sample::Index>(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0..5u8, prop::sample::select(TOKENS)), 1..8),
    ) {
        let all = scripts();
        let (_, original) = &all[which.index(all.len())];
        let mut text = original.clone();
        for (at, kind, token) in edits {
            let mut i = at.index(text.len().max(1)).min(text.len());
            while !text.is_char_boundary(i) {
                i -= 1;
            }
            let line_end = text[i..].find('\n').map_or(text.len(), |k| i + k);
            match kind {
                0 => text.insert_str(i, token),
                1 => {
                    // Up to 8 bytes, cut back to a character's start ("−" is three).
                    let mut end = (i + 8).min(line_end).max(i);
                    while !text.is_char_boundary(end) {
                        end -= 1;
                    }
                    text.replace_range(i..end, "");
                }
                2 => text.replace_range(i..line_end, token),
                3 => {
                    let line_start = text[..i].rfind('\n').map_or(0, |k| k + 1);
                    let line = text[line_start..line_end].to_string();
                    text.insert_str(line_start, &format!("{line}\n"));
                }
                _ => text.insert(i, '\n'),
            }
        }
        run(&text);
    }
}

#[test]
fn non_ascii_right_after_a_failed_parse_is_an_error_not_a_crash() {
    // Found by `random_token_soup_never_panics`: the error wording looked for a number just
    // before the failure and sliced inside the two bytes of `ü`.
    for text in [
        "wait # ü",
        "wait ü",
        "wait 3ü",
        "moveJ p(1ü 2)",
        "let ü = 1",
    ] {
        run(text);
    }
}

#[test]
fn pathological_nesting_and_length_are_errors_not_crashes() {
    run(&format!(
        "let x = {}1{}",
        "(".repeat(10_000),
        ")".repeat(10_000)
    ));
    run(&format!("let x = 1{}\nwait 1s", "+1".repeat(100_000)));
    run(&format!("wait {}1s", "-".repeat(50_000)));
    run(&"repeat 1 {\n".repeat(5_000));
    let mut chain = String::from("proc p0() {\n    wait 1ms\n}\n");
    for k in 1..200 {
        chain.push_str(&format!("proc p{k}() {{\n    p{}()\n}}\n", k - 1));
    }
    chain.push_str("p199()\n");
    run(&chain);
}

#[test]
fn every_real_script_survives_every_single_line_deletion() {
    for (name, text) in scripts() {
        let lines: Vec<&str> = text.lines().collect();
        for k in 0..lines.len() {
            let mut edited = lines.clone();
            edited.remove(k);
            let edited = edited.join("\n");
            let result = std::panic::catch_unwind(|| run(&edited));
            assert!(result.is_ok(), "{name} without line {}", k + 1);
        }
    }
}
