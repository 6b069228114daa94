//! What a line typed at the prompt is: one of the REPL's own commands (`jog x +5`, `where`,
//! `teach A`, ...) or statements of the language. Pure: text in, a command or a usage error
//! out.

use crate::lang::units::Dim;
use crate::lang::value::Value;
use crate::robot::{DOF, Robot};

/// An axis a jog moves along or about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JogAxis {
    /// One joint, from 0.
    Joint(usize),
    /// Along a base-frame axis (0 x, 1 y, 2 z), or the tool's own with `tool`.
    Along {
        /// 0, 1, 2 for x, y, z.
        axis: usize,
        /// The tool frame's axis rather than the base frame's.
        tool: bool,
    },
    /// About an axis through the tool point: the base frame's, or the tool's own with `tool`.
    About {
        /// 0, 1, 2 for x, y, z.
        axis: usize,
        /// The tool frame's axis rather than the base frame's.
        tool: bool,
    },
}

impl JogAxis {
    /// Whether the step is an angle (joints and rotations) rather than a length.
    pub fn angular(self) -> bool {
        !matches!(self, JogAxis::Along { .. })
    }
}

/// How far a jog goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Amount {
    /// The default step, forward (`+`, or nothing) or back (`-`).
    Step {
        /// `-`.
        back: bool,
    },
    /// A given distance (mm) or angle (rad), signed.
    Exactly(f64),
}

/// One jog: along or about what, and how far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jog {
    /// Along or about what.
    pub axis: JogAxis,
    /// How far.
    pub amount: Amount,
}

/// A command of the REPL.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// `jog AXIS [AMOUNT]`.
    Jog(Jog),
    /// `jog speed 20%`: the fraction of the limits jogs move at.
    JogSpeed(f64),
    /// `step 1mm` or `step 2deg`: the default step for lengths (mm) or angles (rad).
    Step {
        /// The step, mm or rad.
        value: f64,
        /// Whether it is an angle.
        angular: bool,
    },
    /// `step` or `jog speed` alone: the settings of jogs.
    JogSettings,
    /// `where`.
    Where,
    /// `teach NAME`.
    Teach(String),
    /// `points`.
    Points,
    /// `save FILE.arm`.
    Save(String),
    /// `load FILE.arm`.
    Load(String),
    /// `run FILE.arm`.
    Run(String),
    /// `stop`.
    Stop,
    /// `help [TOPIC]`.
    Help(Option<String>),
    /// `quit` or `exit`.
    Quit,
}

/// The REPL's command words (what completion offers first).
pub const COMMANDS: &[&str] = &[
    "jog", "step", "where", "teach", "points", "save", "load", "run", "stop", "help", "quit",
    "exit",
];

/// What follows `jog`, for completion and help.
pub const JOG_AXES: &[&str] = &[
    "j1", "j2", "j3", "j4", "j5", "j6", "x", "y", "z", "rx", "ry", "rz", "tool", "speed",
];

/// The line as a REPL command; `None` when it is statements of the language (anything whose
/// first word is not a command word); an error in words for a command used wrongly.
pub fn parse(line: &str, robot: &Robot) -> Option<Result<Command, String>> {
    // A command may end in a comment, as a statement may.
    let line = line.split('#').next().unwrap_or("");
    let words: Vec<&str> = line.split_whitespace().collect();
    let (&first, rest) = words.split_first()?;
    let path = || path_argument(line, first);
    let command = match first {
        "jog" => jog(rest, robot),
        "step" => step(rest, robot),
        "where" => none(rest, Command::Where, "where"),
        "points" => none(rest, Command::Points, "points"),
        "stop" => none(rest, Command::Stop, "stop"),
        "quit" | "exit" => none(rest, Command::Quit, first),
        "teach" => one(rest, "teach NAME").map(|n| Command::Teach(n.to_string())),
        "save" => path().map(Command::Save),
        "load" => path().map(Command::Load),
        "run" => path().map(Command::Run),
        "help" => match rest {
            [] | ["help"] => Ok(Command::Help(None)),
            [topic] => Ok(Command::Help(Some((*topic).to_string()))),
            _ => Err("write `help` or `help TOPIC` (one word)".to_string()),
        },
        _ => return None,
    };
    Some(command)
}

fn none(rest: &[&str], command: Command, word: &str) -> Result<Command, String> {
    if rest.is_empty() {
        Ok(command)
    } else {
        Err(format!("`{word}` takes nothing after it"))
    }
}

/// The file after `save`, `load` or `run`: one word, or a name in double quotes (which may
/// hold spaces).
fn path_argument(line: &str, command: &str) -> Result<String, String> {
    let rest = line.trim_start().strip_prefix(command).unwrap_or("").trim();
    let usage = || format!("write `{command} FILE.arm` (a name with spaces in double quotes)");
    if let Some(quoted) = rest.strip_prefix('"') {
        return match quoted.split_once('"') {
            Some((name, "")) if !name.is_empty() => Ok(name.to_string()),
            _ => Err(usage()),
        };
    }
    match rest.split_whitespace().collect::<Vec<_>>()[..] {
        [one] => Ok(one.to_string()),
        _ => Err(usage()),
    }
}

fn one<'a>(rest: &[&'a str], usage: &str) -> Result<&'a str, String> {
    match rest {
        [one] => Ok(one),
        _ => Err(format!("write `{usage}`")),
    }
}

const JOG_USAGE: &str = "write `jog AXIS [AMOUNT]`: AXIS is j1..j6, x, y, z, rx, ry, rz, or \
                         `tool` and one of x, y, z, rx, ry, rz; AMOUNT is e.g. +5 (deg for \
                         joints and rotations, mm for x, y, z), -2mm, or + or - for the step";

fn jog(rest: &[&str], robot: &Robot) -> Result<Command, String> {
    let (tool, rest) = match rest {
        ["tool", rest @ ..] => (true, rest),
        _ => (false, rest),
    };
    let (name, amount) = match rest {
        [name] => (*name, None),
        [name, amount] => (*name, Some(*amount)),
        _ => return Err(JOG_USAGE.to_string()),
    };
    if name == "speed" && !tool {
        return match amount.map(|a| crate::lang::evaluate(a, robot)) {
            None => Ok(Command::JogSettings),
            Some(Ok(Value::Ratio(r))) if (0.001..=1.0).contains(&r) => Ok(Command::JogSpeed(r)),
            Some(Ok(Value::Ratio(_))) => Err("the jog speed is 0.1% to 100%".into()),
            _ => Err("write `jog speed 20%`: a share of the arm's limits".to_string()),
        };
    }
    let axis = match (name, tool) {
        (j, false) if j.len() == 2 && j.starts_with('j') => {
            let n = j[1..]
                .parse::<usize>()
                .ok()
                .filter(|n| (1..=DOF).contains(n));
            JogAxis::Joint(n.ok_or_else(|| format!("the joints are j1 to j{DOF}"))? - 1)
        }
        ("x" | "y" | "z", _) => JogAxis::Along {
            axis: xyz(name),
            tool,
        },
        ("rx" | "ry" | "rz", _) => JogAxis::About {
            axis: xyz(&name[1..]),
            tool,
        },
        _ => {
            // With `tool`, only the tool frame's axes.
            let axes = (JOG_AXES.iter().copied())
                .filter(|a| *a != "tool" && *a != "speed" && !(tool && a.starts_with('j')));
            // A single letter is as near every other axis letter: no guess.
            let guess = (name.len() > 1).then(|| crate::lang::suggest::closest(name, axes));
            return Err(match guess.flatten() {
                Some(a) => format!("`{name}` is no axis: did you mean `{a}`? {JOG_USAGE}"),
                None => JOG_USAGE.to_string(),
            });
        }
    };
    let amount = match amount {
        None | Some("+") => Amount::Step { back: false },
        Some("-") => Amount::Step { back: true },
        Some(text) => Amount::Exactly(quantity(text, axis.angular(), robot)?),
    };
    // A turn is a straight line in orientation, which goes the short way round: one of more
    // than half a turn would turn the other way.
    if let (JogAxis::About { .. }, Amount::Exactly(v)) = (axis, amount) {
        if v.abs() > std::f64::consts::PI + 1e-12 {
            return Err(format!(
                "a turn is at most 180deg either way (it goes the short way round); turn in \
                 steps, or jog a joint (`jog j6 {}`)",
                crate::diagnostic::short(v.to_degrees())
            ));
        }
    }
    Ok(Command::Jog(Jog { axis, amount }))
}

fn xyz(name: &str) -> usize {
    match name {
        "x" => 0,
        "y" => 1,
        _ => 2,
    }
}

/// A jog amount: a plain number in the default unit (deg or mm), or a quantity with its unit.
fn quantity(text: &str, angular: bool, robot: &Robot) -> Result<f64, String> {
    let (unit, dim) = if angular {
        ("deg", Dim::ANGLE)
    } else {
        ("mm", Dim::LENGTH)
    };
    // The language has no unary plus; `+5` is how a jog forward is written. One sign only.
    let written = text.strip_prefix('+').unwrap_or(text);
    if text.chars().take_while(|c| matches!(c, '+' | '-')).count() > 1 {
        return Err(format!("`{text}`: write one sign, e.g. +5 or -5"));
    }
    let value = match crate::lang::evaluate(written, robot) {
        Ok(Value::Number(v)) if angular => Ok(v.to_radians()),
        Ok(Value::Number(v)) => Ok(v),
        Ok(Value::Quantity(v, d)) if d == dim => Ok(v),
        Ok(other) => Err(format!(
            "`{text}` is {}, not {}",
            other.kind(),
            dim.article_name()
        )),
        Err(why) => Err(format!("`{text}`: {why}")),
    }?;
    // A jog is a small step: at most a full turn, or the arm's whole reach.
    let (most, shown) = if angular {
        (std::f64::consts::TAU, "360deg".to_string())
    } else {
        (
            2.0 * robot.span(),
            format!("{}mm", (2.0 * robot.span()).round()),
        )
    };
    if !value.is_finite() {
        Err(format!(
            "`{text}` is not a finite amount (write e.g. +5 or -2{unit})"
        ))
    } else if value.abs() > most {
        Err(format!(
            "`{text}` is more than a jog: at most {shown} either way"
        ))
    } else {
        Ok(value)
    }
}

fn step(rest: &[&str], robot: &Robot) -> Result<Command, String> {
    let usage = "write `step 1mm` (the step of x, y, z) or `step 2deg` (of joints and rotations)";
    let text = match rest {
        [] => return Ok(Command::JogSettings),
        [text] => text,
        _ => return Err(usage.to_string()),
    };
    match crate::lang::evaluate(text, robot) {
        Ok(Value::Quantity(v, d)) if d == Dim::ANGLE && v > std::f64::consts::PI + 1e-12 => {
            Err("an angle step is at most 180deg (a turn goes the short way round)".to_string())
        }
        Ok(Value::Quantity(v, d)) if d == Dim::LENGTH && v > 2.0 * robot.span() => Err(format!(
            "a length step is at most {}mm, the arm's whole reach",
            (2.0 * robot.span()).round()
        )),
        Ok(Value::Quantity(v, d)) if (d == Dim::LENGTH || d == Dim::ANGLE) && v > 0.0 => {
            Ok(Command::Step {
                value: v,
                angular: d == Dim::ANGLE,
            })
        }
        Ok(Value::Quantity(v, d)) if d == Dim::LENGTH || d == Dim::ANGLE => Err(format!(
            "a step is above zero, not {}",
            Value::Quantity(v, d)
        )),
        _ => Err(usage.to_string()),
    }
}

/// Whether the braces of `text` are all closed (outside strings and comments): a line with an
/// open `{` goes on on the next line.
pub fn complete(text: &str) -> bool {
    let mut depth: i64 = 0;
    for line in text.lines() {
        let mut in_string = false;
        let mut escaped = false;
        for c in line.chars() {
            match (in_string, c) {
                (true, '\\') if !escaped => {
                    escaped = true;
                    continue;
                }
                (true, '"') if !escaped => in_string = false,
                (false, '"') => in_string = true,
                (false, '#') => break,
                (false, '{') => depth += 1,
                (false, '}') => depth -= 1,
                _ => {}
            }
            escaped = false;
        }
    }
    depth <= 0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(line: &str) -> Option<Result<Command, String>> {
        parse(line, &Robot::zju1())
    }

    #[test]
    fn jogs_take_an_axis_and_an_amount_in_default_or_given_units() {
        let jog = |axis, amount| Some(Ok(Command::Jog(Jog { axis, amount })));
        assert_eq!(
            p("jog j1 +5"),
            jog(JogAxis::Joint(0), Amount::Exactly(5f64.to_radians()))
        );
        assert_eq!(
            p("jog x -10"),
            jog(
                JogAxis::Along {
                    axis: 0,
                    tool: false
                },
                Amount::Exactly(-10.0)
            )
        );
        assert_eq!(
            p("jog tool z 5"),
            jog(
                JogAxis::Along {
                    axis: 2,
                    tool: true
                },
                Amount::Exactly(5.0)
            )
        );
        assert_eq!(
            p("jog z -1cm"),
            jog(
                JogAxis::Along {
                    axis: 2,
                    tool: false
                },
                Amount::Exactly(-10.0)
            )
        );
        assert_eq!(
            p("jog rz 0.5rad"),
            jog(
                JogAxis::About {
                    axis: 2,
                    tool: false
                },
                Amount::Exactly(0.5)
            )
        );
        assert_eq!(
            p("jog tool ry -"),
            jog(
                JogAxis::About {
                    axis: 1,
                    tool: true
                },
                Amount::Step { back: true }
            )
        );
        assert_eq!(
            p("jog y"),
            jog(
                JogAxis::Along {
                    axis: 1,
                    tool: false
                },
                Amount::Step { back: false }
            )
        );
        assert_eq!(p("jog speed 20%"), Some(Ok(Command::JogSpeed(0.2))));
    }

    #[test]
    fn wrong_jogs_say_how_to_write_them() {
        for bad in [
            "jog",
            "jog j7 5",
            "jog j0 5",
            "jog w 5",
            "jog x 5deg",
            "jog j1 5mm",
            "jog x nan",
            "jog x 1e999",
            "jog speed 0%",
            "jog speed 150%",
            "jog speed 20",
            "jog x 1 2",
            "jog tool j1 5",
            "jog x \"a\"",
            "jog x 1e300",
            "jog j1 361",
            "jog x --5",
            "jog x +-5",
            "jog speed 0.01%",
        ] {
            let found = p(bad);
            assert!(matches!(found, Some(Err(_))), "{bad}: {found:?}");
        }
        let Some(Err(why)) = p("jog x 5deg") else {
            panic!("accepted");
        };
        assert!(why.contains("an angle, not a length"), "{why}");
        // A misspelt axis is taken for the nearest one (of the tool's frame, after `tool`).
        let why = |line| match p(line) {
            Some(Err(why)) => why,
            other => panic!("{line}: {other:?}"),
        };
        assert!(why("jog zz 5").starts_with("`zz` is no axis: did you mean `z`?"));
        assert!(why("jog j11 5").contains("did you mean `j1`?"));
        assert!(why("jog tool rzz 5").contains("did you mean `rz`?"));
        assert!(!why("jog w 5").contains("did you mean"));
    }

    #[test]
    fn other_commands_and_statements() {
        assert_eq!(
            p("step 2deg"),
            Some(Ok(Command::Step {
                value: 2f64.to_radians(),
                angular: true
            }))
        );
        assert_eq!(
            p("step 1mm"),
            Some(Ok(Command::Step {
                value: 1.0,
                angular: false
            }))
        );
        assert!(matches!(p("step -1mm"), Some(Err(_))));
        assert!(matches!(p("step 5"), Some(Err(_))));
        assert!(matches!(p("step 181deg"), Some(Err(_))));
        assert!(matches!(p("step 5000mm"), Some(Err(_))));
        assert_eq!(p("teach A"), Some(Ok(Command::Teach("A".into()))));
        assert!(matches!(p("teach"), Some(Err(_))));
        assert_eq!(p("save out.arm"), Some(Ok(Command::Save("out.arm".into()))));
        assert_eq!(
            p("save \"my points.arm\""),
            Some(Ok(Command::Save("my points.arm".into())))
        );
        assert!(matches!(p("save \"open"), Some(Err(_))));
        assert!(matches!(p("save a b"), Some(Err(_))));
        assert!(matches!(p("load"), Some(Err(_))));
        // A trailing comment, as statements take one.
        assert_eq!(p("where # now"), Some(Ok(Command::Where)));
        assert_eq!(
            p("teach A # the first"),
            Some(Ok(Command::Teach("A".into())))
        );
        assert_eq!(p("step"), Some(Ok(Command::JogSettings)));
        assert_eq!(p("jog speed"), Some(Ok(Command::JogSettings)));
        assert_eq!(p("help help"), Some(Ok(Command::Help(None))));
        assert_eq!(p("  where  "), Some(Ok(Command::Where)));
        assert!(matches!(p("where now"), Some(Err(_))));
        assert_eq!(p("help jog"), Some(Ok(Command::Help(Some("jog".into())))));
        assert_eq!(p("exit"), Some(Ok(Command::Quit)));
        // The language's statements, `home` among them, are not commands.
        assert_eq!(p("moveJ p(250, 0, 200, 180, 0, 0)"), None);
        assert_eq!(p("home"), None);
        assert_eq!(p("   "), None);
        assert_eq!(p("jogger(1)"), None);
    }

    #[test]
    fn open_braces_continue_the_input() {
        assert!(complete("moveJ A"));
        assert!(!complete("repeat 3 {"));
        assert!(!complete("repeat 3 {\n  proc x() {\n}"));
        assert!(complete("repeat 3 {\n  moveJ A\n}"));
        assert!(complete("log \"{\""));
        assert!(complete("moveJ A # {"));
        assert!(!complete("log \"\\\"\" {"));
    }
}
