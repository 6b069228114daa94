//! The planner's messages: every diagnostic it reports, worded in one place (a motion too
//! long or too short for its `in`, a line that cannot be drawn, lines that cannot fly into each
//! other, a path that swings past a joint limit, a run that cannot be timed).

use super::limits::DURATION_TOLERANCE;
use super::line::{Along, LineError, LinePath, LineProfile};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic};
use crate::geometry::rad_to_deg;
use crate::robot::{IkError, ReachFailure, Singularity};
use crate::source::Span;

/// A motion or a wait longer than the planner takes (`wait`: whether it is a wait).
pub(super) fn too_long(span: Span, duration: f64, wait: bool) -> Diagnostic {
    let help = if wait {
        "a wait may take at most 24 h"
    } else {
        "a motion may take at most 1 h; raise its speed or acceleration, or shorten `in`"
    };
    Diagnostic::error(
        Code::Range,
        span,
        format!("this would take {} s", short(duration)),
    )
    .label("too long")
    .help(help)
}

/// `in D` shorter than the motion can be (`shortest` infinite: no duration fits at all).
pub(super) fn too_short(span: Span, asked: f64, shortest: f64) -> Diagnostic {
    if !shortest.is_finite() {
        return Diagnostic::error(
            Code::Range,
            span,
            "this motion cannot be timed within its speed, acceleration and jerk settings",
        )
        .label("no duration fits")
        .help("the settings in effect are too small to work with; raise them");
    }
    let next_ms = ((shortest - DURATION_TOLERANCE) * 1000.0).ceil() / 1000.0;
    too_short_help(
        span,
        asked,
        format!(
            "the shortest feasible duration is {shortest:.3} s; write `in {}s` or more, or leave \
             `in` out",
            short(next_ms)
        ),
    )
}

/// `in D` shorter than a motion flying from or into a line can be, `write` the least
/// duration (whole ms) it can take, if one was found: such a motion cannot take every
/// duration longer than its shortest, so the help names no more than that one.
pub(super) fn too_short_writing(
    span: Span,
    asked: f64,
    shortest: f64,
    write: Option<f64>,
) -> Diagnostic {
    let help = match write {
        Some(write) => format!(
            "the least duration its joints can take exactly, in whole milliseconds, is {} s (a \
             joint still moving from or into a line cannot take every duration above its \
             shortest, {shortest:.4} s); write `in {}s`, or leave `in` out",
            short(write),
            short(write)
        ),
        None => format!(
            "no duration its joints can take exactly was found (a joint still moving from or \
             into a line cannot take every duration above its shortest, {shortest:.4} s): \
             leave `in` out, or add a `via` point, whose stop takes up the time"
        ),
    };
    too_short_help(span, asked, help)
}

/// `in D` too short, with its help.
fn too_short_help(span: Span, asked: f64, help: String) -> Diagnostic {
    Diagnostic::error(
        Code::Duration,
        span,
        format!("this motion cannot be done in {} s", short(asked)),
    )
    .label("too short within the limits")
    .help(help)
}

/// The diagnostic for a line that cannot be drawn. `length` is the line's, mm. Whatever
/// happens as a line runs into a singularity (it comes too near, a joint jumps across it, the
/// wrist centre passes inside the shoulder's reach round the base axis) is an
/// `arm::singularity`.
pub(super) fn line_error(e: &LineError, span: Span, branch: &str, length: f64) -> Diagnostic {
    // `12 mm from its start`, or for a line that only turns the tool, `30 deg into its turn`.
    let from_start = |at: &Along| {
        if at.moves {
            format!("{:.0} mm from its start", at.mm)
        } else {
            format!("{:.0} deg into its turn", rad_to_deg(at.rad))
        }
    };
    let place = |at: &Along| {
        if at.moves {
            format!("{:.0} mm along this line", at.mm)
        } else {
            format!("{:.0} deg into the turn", rad_to_deg(at.rad))
        }
    };
    // A place within a grid step or two of the end (1 mm, or 1% of a long line).
    let at_end = |at: &Along| at.moves && length - at.mm <= (0.01 * length).max(1.5);
    match e {
        LineError::Unreachable {
            at,
            error:
                IkError::OutOfReach {
                    failure: ReachFailure::NearBaseAxis,
                    by_mm,
                },
        } => into_the_shoulder(span, &from_start(at), &place(at), *by_mm),
        LineError::Unreachable { at, error } => {
            let (code, what, help) = match error {
                IkError::JointLimit { joint, limit, .. } => (
                    Code::Limit,
                    format!("takes joint {joint} past its limit"),
                    format!(
                        "joint {joint} reaches its limit of {} deg there, on branch {branch}",
                        short(rad_to_deg(*limit))
                    ),
                ),
                IkError::BranchUnavailable { .. } => (
                    Code::Branch,
                    format!("would have to leave branch {branch}"),
                    format!("there, {error}"),
                ),
                _ => (
                    Code::Reach,
                    "leaves the arm's reach".to_string(),
                    format!("there: {error}"),
                ),
            };
            Diagnostic::error(code, span, format!("the line {what} {}", from_start(at)))
                .label(place(at))
                .help(format!("{help}; move the target, or reach it with `moveJ`"))
        }
        LineError::Singular { at, which } if at_start(at) => starts_singular(span, *which),
        LineError::Singular { at, which } => Diagnostic::error(
            Code::Singularity,
            span,
            if at_end(at) {
                format!(
                    "the line runs into the {which} singularity at its end ({})",
                    from_start(at)
                )
            } else {
                format!(
                    "the line passes through the {which} singularity {}",
                    from_start(at)
                )
            },
        )
        .label(place(at))
        .help(format!(
            "joint speeds grow without bound at a singularity; move the line away from it ({}), \
             or use `moveJ`",
            singularity_words(*which)
        )),
        LineError::Jump { at, joint, near } => Diagnostic::error(
            Code::Singularity,
            span,
            if at_end(at) {
                format!(
                    "the line runs into the {near} singularity at its end ({}): joint {joint} \
                     would jump there",
                    from_start(at)
                )
            } else {
                format!(
                    "the line passes the {near} singularity {}: joint {joint} would jump there",
                    from_start(at)
                )
            },
        )
        .label(place(at))
        .help(format!(
            "the arm's configuration is not continuous there: the line passes by the {near} \
             singularity ({}); move the line away from it, or reach the target with `moveJ`",
            singularity_words(*near)
        )),
    }
}

/// A line whose wrist centre would pass inside what the shoulder reaches round the base axis:
/// it runs into the shoulder singularity on the way.
fn into_the_shoulder(span: Span, from_start: &str, place: &str, by_mm: f64) -> Diagnostic {
    Diagnostic::error(
        Code::Singularity,
        span,
        format!("the line runs into the shoulder singularity {from_start}"),
    )
    .label(place)
    .help(format!(
        "past it the wrist centre would be {by_mm:.1} mm too close to joint 1's axis for any \
         configuration; keep the line farther from the base axis, or reach the target with \
         `moveJ`"
    ))
}

/// `turns the tool 20 deg over 100 mm`.
fn turn_words(p: &LinePath) -> String {
    format!(
        "turns the tool {:.1} deg over {:.1} mm",
        rad_to_deg(p.twist().fixed_rows::<3>(3).norm()),
        p.length()
    )
}

/// Whether a place along a line is where it starts (its first half millimetre or degree).
fn at_start(at: &Along) -> bool {
    if at.moves {
        at.mm < 0.5
    } else {
        rad_to_deg(at.rad) < 0.5
    }
}

/// A line that starts at singularity `which`: the pose before it is singular.
fn starts_singular(span: Span, which: Singularity) -> Diagnostic {
    Diagnostic::error(
        Code::Singularity,
        span,
        format!("the line starts at the {which} singularity"),
    )
    .label("starts at a singular pose")
    .help(format!(
        "the pose before this line is singular ({}{}), and no straight line can start there: \
         `moveJ` to a pose clear of it first, or use `moveJ` for this motion",
        singularity_words(which),
        if which == Singularity::Elbow {
            "; so is every mission's start, all joints at 0, the arm stretched straight up"
        } else {
            ""
        }
    ))
}

/// Where a singularity is, in words.
fn singularity_words(which: Singularity) -> &'static str {
    match which {
        Singularity::Wrist => "joint 5 at ±90 deg",
        Singularity::Elbow => "the elbow stretched straight",
        Singularity::Shoulder => "the wrist centre over the base axis",
    }
}

/// Two lines flying into each other that meet at a corner (`angle`, deg; 0 when they are in
/// line but turn the tool differently). `fly` is the first line's `fly`, `next` the second's
/// target.
pub(super) fn corner(
    fly: Span,
    angle: Option<f64>,
    first: &LinePath,
    next: Span,
    second: &LinePath,
) -> Diagnostic {
    match angle {
        Some(angle) => Diagnostic::error(
            Code::Fly,
            fly,
            "the tool cannot fly through this corner between two lines",
        )
        .label(format!("the lines meet at {} deg", short(angle)))
        .help(
            "a corner can only be passed by stopping: remove `fly`, or round the \
             corner with a `moveJ` between the lines",
        ),
        // In line, but the tool's turning does not carry on: its angular velocity would jump
        // where they meet.
        None => Diagnostic::error(
            Code::Fly,
            fly,
            "the tool cannot fly from this line into the next: they turn it differently",
        )
        .label(format!("this line {}", turn_words(first)))
        .help(
            "lines that fly into each other must turn the tool about the same axis, \
             in proportion to the distance: remove `fly`, or let one line do the \
             turning",
        ),
    }
    .with_secondary(next, format!("the next line {}", turn_words(second)))
}

/// A line with `in D` whose speed where it meets the line it flies with cannot agree with
/// that line's: `before` ends, `after` starts there.
pub(super) fn speeds_disagree(span: Span, before: &LineProfile, after: &LineProfile) -> Diagnostic {
    Diagnostic::error(
        Code::Duration,
        span,
        "with this duration, the line cannot meet the line it flies with at one speed",
    )
    .label(format!(
        "the lines would meet at {} and {}",
        speed_words(before, true),
        speed_words(after, false)
    ))
    .help(
        "in a group of lines that fly into each other, give `in` to one line only, or \
         stop between the lines (remove `fly`)",
    )
}

/// The tool's speed where a line ends or starts, in words: `80 mm/s`, or `40 deg/s` for a
/// line that only turns the tool.
fn speed_words(p: &LineProfile, at_end: bool) -> String {
    let rate = if at_end {
        p.exit_rate()
    } else {
        p.entry_rate()
    };
    let path = p.path();
    if path.length() > 0.0 {
        format!("{:.1} mm/s", rate * path.length())
    } else {
        format!(
            "{:.1} deg/s",
            rad_to_deg(rate * path.twist().fixed_rows::<3>(3).norm())
        )
    }
}

/// The path through a run's points swings `joint` (0-based) to `value` (rad), past its
/// `limit`, on the way to the target of the statement at `span`.
pub(super) fn swings_past_limit(span: Span, joint: usize, value: f64, limit: f64) -> Diagnostic {
    Diagnostic::error(
        Code::Limit,
        span,
        format!(
            "the path through these points swings joint {} to {} deg, past its limit of {} deg",
            joint + 1,
            short(rad_to_deg(value)),
            short(rad_to_deg(limit))
        ),
    )
    .label("on the way to this target")
    .help(
        "the smooth path through the points overshoots between them: move a via point \
         away from the limit, add one where the joint turns back, or split the motion",
    )
}

/// A joint move (its target at `span`) that no duration fits: the velocity it must start or
/// end with is beyond a joint's limit.
pub(super) fn cannot_be_timed(span: Span) -> Diagnostic {
    Diagnostic::error(
        Code::Limit,
        span,
        "this joint move cannot be timed within the joint limits",
    )
    .label("no duration keeps every joint within its limits")
    .help("the velocity it must start or end with is beyond a joint's limit; slow the line next to it")
}
