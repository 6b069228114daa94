//! `fly` only where the arm can fly through: before another motion, with at most suction and
//! log statements between (they happen as the arm passes the target).

use crate::diagnostic::{Code, Diagnostic, Diagnostics};
use crate::lang::mission::{InstructionKind, Mission};

pub(super) fn check(mission: &Mission, diagnostics: &mut Diagnostics) {
    let instructions = &mission.instructions;
    for (i, instruction) in instructions.iter().enumerate() {
        let InstructionKind::Move(mv) = &instruction.kind else {
            continue;
        };
        let Some(fly) = mv.fly else { continue };
        let next = instructions[i + 1..].iter().find(|n| {
            !matches!(
                n.kind,
                InstructionKind::Suction(_) | InstructionKind::Log(_)
            )
        });
        let problem = match next {
            Some(n) if matches!(n.kind, InstructionKind::Move(_)) => None,
            Some(n) => Some((
                "`fly` before a `wait`: the arm cannot fly through a stop".to_string(),
                Some(n.span),
            )),
            None => Some((
                "`fly` on the last motion: there is no motion to fly into".to_string(),
                None,
            )),
        };
        if let Some((message, wait)) = problem {
            let mut d = Diagnostic::error(Code::Fly, fly, message)
                .label("the arm would not stop here")
                .help("remove `fly`, or follow this motion directly with another one (only `suction` and `log` may come between)")
                .called_from(&instruction.calls);
            if let Some(w) = wait {
                if w.file == fly.file {
                    d = d.with_secondary(w, "the arm must stop for this");
                }
            }
            diagnostics.push(d);
        }
    }
}
