//! `help [TOPIC]`: what each command does, in a few lines.

/// The topics, with their text.
const TOPICS: &[(&str, &str)] = &[
    (
        "jog",
        "jog AXIS [AMOUNT]   move the arm a small step, checked first like any statement\n\
         \x20 jog j1 +5          joint 1 by 5 deg (j1 to j6)\n\
         \x20 jog x -10          the tool point 10 mm along the base's x, in a straight line (x, y, z)\n\
         \x20 jog tool z 5       5 mm along the tool's own z (tool x, tool y, tool z)\n\
         \x20 jog rz 5           turn 5 deg about the base's z through the tool point (rx, ry, rz)\n\
         \x20 jog tool rx 5      turn about the tool's own x\n\
         \x20 jog x +   jog x -  the step (see `help step`) forward or back\n\
         \x20 jog speed 20%      the share of the arm's limits jogs move at (20% to start)\n\
         Amounts take units too: `jog z -1cm`, `jog j6 0.1rad`. A jog that would leave the joint\n\
         limits or the reach, or collide, is refused with the reason, and the arm does not move.",
    ),
    (
        "step",
        "step 1mm    the step of `jog x +` (x, y, z); 5 mm to start\n\
         step 2deg   the step of `jog j1 +` and `jog rx +`; 5 deg to start",
    ),
    (
        "where",
        "where   the joints, the tool point's pose p(x, y, z, rx, ry, rz) (mm, deg, X-Y'-Z'),\n\
         \x20       the IK branch as conf(shoulder, elbow, wrist), the suction and the held block",
    ),
    (
        "teach",
        "teach NAME   bind the tool point's pose now to NAME: later statements can use it\n\
         \x20            (`moveL NAME`, `above(NAME, 20mm)`); teaching NAME again replaces the\n\
         \x20            point. Where another IK branch also reaches the pose, it says which\n\
         \x20            `conf(...)` brings the arm back as taught. `points` lists them.",
    ),
    (
        "points",
        "points   the points taught so far, with their poses",
    ),
    (
        "save",
        "save FILE.arm   write the taught points as `let` lines that `arm check` accepts and\n\
         \x20               `import` or `load` bring back (a comment gives the conf(...) that\n\
         \x20               reaches a point as taught, where another branch also could). It\n\
         \x20               writes over no other file than one of points it wrote or loaded;\n\
         \x20               loaded points are saved again with the new ones.",
    ),
    (
        "load",
        "load FILE.arm   bring in a script's names, procedures and scene; its motions, waits and\n\
         \x20               settings do not run. A file is loaded once per session.",
    ),
    (
        "run",
        "run FILE.arm   check the script from where the arm is now, then run it, and on the\n\
         \x20              simulator check its `expect`s on where the blocks end. The script\n\
         \x20              sees its own names and imports, not the session's (`save` taught\n\
         \x20              points and `import` them); it declares no blocks, or the session's.",
    ),
    (
        "stop",
        "stop   stop any motion and switch the drives off (the next motion switches them on\n\
         \x20      again). Ctrl-C during a motion stops it too.",
    ),
    (
        "statements",
        "Any statement of the language runs as typed, from where the arm is: moveJ, moveL, home,\n\
         via, fly, suction on/off, wait, log, let, proc, a call, repeat and for (a `{` goes on\n\
         over the next lines until it is closed), settings (speed, accel, jerk, tool) and the\n\
         scene (table, obstacle, block). Each is checked and planned first; an error is shown\n\
         as `arm check` shows it, and nothing moves. Each input runs on its own: motions that\n\
         `fly` into each other go in one input. `top(b)` is where block b is now. An\n\
         expression alone (`top(b)`, `A`) prints its value. See docs/language.md.",
    ),
    (
        "keys",
        "Tab completes commands, keywords and names; up and down go through the history (kept\n\
         between sessions); Ctrl-C during a motion stops the arm, at the prompt clears the line;\n\
         Ctrl-D (or `quit`) ends the session, drives off.",
    ),
];

/// The overview, or a topic's text; an unknown topic lists the topics.
pub fn help(topic: Option<&str>) -> Result<String, String> {
    let names: Vec<&str> = TOPICS.iter().map(|(n, _)| *n).collect();
    match topic {
        None => Ok(format!(
            "Commands:\n\
             \x20 jog AXIS [AMOUNT]   move by a small step: jog j1 +5, jog x -10, jog tool z 5, jog rz 5\n\
             \x20 jog speed 20%       how fast jogs move;  step 1mm, step 2deg: the default steps\n\
             \x20 where               joints, tool pose, branch, suction, held block\n\
             \x20 teach NAME          name the pose the arm is at;  points: list them\n\
             \x20 save FILE.arm       write the taught points as a script\n\
             \x20 load FILE.arm       bring in a script's names, procedures and scene\n\
             \x20 run FILE.arm        run a script from where the arm is\n\
             \x20 stop                stop, drives off;  quit, exit or Ctrl-D: end the session\n\
             \x20 help TOPIC          more on one of: {}\n\
             Anything else is statements of the language (help statements).",
            names.join(", ")
        )),
        Some(t) => TOPICS
            .iter()
            .find(|(n, _)| *n == t)
            .map(|(_, text)| (*text).to_string())
            .ok_or_else(|| {
                let guess = crate::lang::suggest::closest(t, names.iter().copied())
                    .map(|n| format!("did you mean `{n}`? "))
                    .unwrap_or_default();
                format!(
                    "no help on `{t}`: {guess}the topics are {}",
                    names.join(", ")
                )
            }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_has_a_topic_and_unknown_topics_list_them() {
        for command in super::super::command::COMMANDS {
            if matches!(*command, "help" | "quit" | "exit") {
                continue;
            }
            let text = help(Some(command)).unwrap_or_else(|e| panic!("{e}"));
            assert!(text.contains(command), "{command}: {text}");
        }
        let Err(why) = help(Some("fly")) else {
            panic!("a topic `fly`");
        };
        assert!(why.contains("jog, step, where"), "{why}");
        assert!(!why.contains("did you mean"), "{why}");
        // A misspelt topic is taken for the nearest one.
        let Err(why) = help(Some("statments")) else {
            panic!("a topic `statments`");
        };
        assert!(why.contains("did you mean `statements`?"), "{why}");
        assert!(help(None).is_ok_and(|t| t.contains("help TOPIC")));
    }
}
