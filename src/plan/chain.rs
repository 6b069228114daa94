//! Fly chains: motions joined by `fly`, from rest to rest, planned as a whole.
//!
//! A chain is cut into parts: each line on its own, and the runs of joint moves between them.
//! Every line's path is analysed once (IK along it, `line::path`); the lines are then timed
//! and agree on their speeds where they meet (`joins.rs`), and each run of joint moves is timed
//! between the lines next to it (`joint_run.rs`). A joint move may not manage to take over from
//! a fast line (or hand over to one): then the whole chain is planned again with the lines
//! handing over at a lower share of the joint limits ([`super::limits::HANDOVER_TRIES`]),
//! their paths shared with the attempt before.

use std::sync::Arc;

use super::Planner;
use super::limits::HANDOVER_TRIES;
use super::line::{LinePath, LineProfile};
use super::messages;
use super::trajectory::{EventKind, Motion, SegmentKind};
use crate::check::{ResolvedMove, Step};
use crate::diagnostic::Diagnostics;
use crate::geometry::{Pose, rad_to_deg};
use crate::lang::mission::{InstructionKind, Mission, Move, MoveKind, Target};

/// One motion of a chain.
pub(super) struct ChainMotion<'m> {
    /// Its instruction.
    pub(super) index: usize,
    /// The motion as the script gives it.
    pub(super) mv: &'m Move,
    /// Its targets resolved to joints.
    pub(super) resolved: &'m ResolvedMove,
    /// Suction and log statements right after it (they happen as it ends).
    pub(super) after: Vec<(usize, EventKind)>,
}

/// A chain in parts: lines, and runs of joint moves between them.
#[derive(Clone)]
pub(super) enum Part {
    /// One line: `motion` (an index into the chain's motions), its path, and once timed its
    /// profile.
    Line {
        /// Which motion of the chain.
        motion: usize,
        /// The analysed path, shared by every timing of it.
        path: Arc<LinePath>,
        /// The timed line (none before timing).
        profile: Option<Box<LineProfile>>,
    },
    /// Consecutive joint moves (indices into the chain's motions).
    Joints {
        /// Which motions of the chain.
        motions: Vec<usize>,
    },
}

impl Planner<'_> {
    /// Plans the chain of motions from instruction `first` to `last`.
    pub(super) fn chain(&mut self, first: usize, last: usize, steps: &[&Step]) {
        let motions = chain_motions(self.mission, first, last, steps);
        let Some(parts) = self.chain_parts(&motions) else {
            return;
        };
        let mixed = self.chain_mixes_lines_and_joints(first, last);
        // A joint move may not manage to take over from a fast line (or hand over to one):
        // then the lines hand over slower, and the chain is planned again.
        let outer = std::mem::take(&mut self.diagnostics);
        let (segments, events, time, q, tool) = (
            self.trajectory.segments.len(),
            self.trajectory.events.len(),
            self.time,
            self.q,
            self.tool,
        );
        for (attempt, handover) in HANDOVER_TRIES.iter().enumerate() {
            self.handover = *handover;
            self.chain_once(&motions, parts.clone());
            if !self.diagnostics.has_errors() || !mixed || attempt + 1 == HANDOVER_TRIES.len() {
                break;
            }
            self.trajectory.segments.truncate(segments);
            self.trajectory.events.truncate(events);
            (self.time, self.q, self.tool) = (time, q, tool);
            self.diagnostics = Diagnostics::new();
        }
        let found = std::mem::replace(&mut self.diagnostics, outer);
        self.diagnostics.extend(found);
    }

    /// Whether the chain from `first` to `last` has both lines and joint moves.
    fn chain_mixes_lines_and_joints(&self, first: usize, last: usize) -> bool {
        let kinds: Vec<MoveKind> = self.mission.instructions[first..=last]
            .iter()
            .filter_map(|i| match &i.kind {
                InstructionKind::Move(mv) => Some(mv.kind),
                _ => None,
            })
            .collect();
        kinds.contains(&MoveKind::Linear) && kinds.contains(&MoveKind::Joint)
    }

    /// The chain's parts, every line's path analysed; `None` (with the findings reported) when
    /// a line cannot be drawn or two lines cannot fly into each other.
    fn chain_parts(&mut self, motions: &[ChainMotion<'_>]) -> Option<Vec<Part>> {
        let mut parts: Vec<Part> = Vec::new();
        let mut drawable = true;
        for (m, motion) in motions.iter().enumerate() {
            if motion.mv.kind == MoveKind::Linear {
                match self.analyse_line(motion) {
                    Some(path) => parts.push(Part::Line {
                        motion: m,
                        path: Arc::new(path),
                        profile: None,
                    }),
                    None => drawable = false,
                }
            } else if let Some(Part::Joints { motions }) = parts.last_mut() {
                motions.push(m);
            } else {
                parts.push(Part::Joints { motions: vec![m] });
            }
        }
        (drawable && self.check_corners(motions, &parts)).then_some(parts)
    }

    /// Plans the chain once from its parts, lines handing over at `self.handover`.
    fn chain_once(&mut self, motions: &[ChainMotion<'_>], mut parts: Vec<Part>) {
        self.time_lines(motions, &mut parts);
        for (p, part) in parts.iter().enumerate() {
            let before = p
                .checked_sub(1)
                .and_then(|k| super::joins::line_end(&parts[k], true));
            let after = super::joins::line_end(parts.get(p + 1).unwrap_or(part), false)
                .filter(|_| p + 1 < parts.len());
            match part {
                Part::Line {
                    motion,
                    profile: Some(profile),
                    ..
                } => {
                    let m = &motions[*motion];
                    match m.mv.duration {
                        // A line of no length with `in D`: hold for D.
                        Some((d, _)) if profile.duration() == 0.0 => {
                            self.push(m.index, SegmentKind::MoveL, d, Motion::Hold(self.q));
                        }
                        _ => self.push(
                            m.index,
                            SegmentKind::MoveL,
                            profile.duration(),
                            Motion::Line(Arc::new(profile.as_ref().clone())),
                        ),
                    }
                    self.q = m.resolved.end;
                    self.after(m);
                }
                Part::Line { .. } => return,
                Part::Joints { motions: run } => {
                    if !self.joint_run(motions, run, before, after) {
                        return;
                    }
                }
            }
        }
    }

    /// Runs the suction and log statements that follow a motion.
    pub(super) fn after(&mut self, m: &ChainMotion<'_>) {
        for (index, kind) in m.after.clone() {
            self.event(index, kind);
        }
    }

    /// The path of a line motion, or `None` with the reason reported.
    fn analyse_line(&mut self, m: &ChainMotion<'_>) -> Option<LinePath> {
        let tooled = self.robot.clone().with_tool(m.mv.tool);
        let end: Pose = match m.mv.target.target {
            Target::Pose(p) => p,
            Target::Joints(q) => tooled.fk(&q),
        };
        let branch = m
            .resolved
            .branch
            .unwrap_or_else(|| tooled.branch_of(&m.resolved.start).0);
        match LinePath::analyse(&tooled, &m.resolved.start, &end, branch) {
            Ok(path) => Some(path),
            Err(e) => {
                let instruction = &self.mission.instructions[m.index];
                let length = (end.translation.vector
                    - tooled.fk(&m.resolved.start).translation.vector)
                    .norm();
                let d = messages::line_error(&e, m.mv.target.span, &branch.to_string(), length);
                self.report(instruction, d);
                None
            }
        }
    }

    /// Lines that fly into each other must be collinear: the tool cannot pass a corner with a
    /// continuous velocity.
    fn check_corners(&mut self, motions: &[ChainMotion<'_>], parts: &[Part]) -> bool {
        for pair in parts.windows(2) {
            let (
                Part::Line {
                    motion: a,
                    path: pa,
                    ..
                },
                Part::Line {
                    motion: b,
                    path: pb,
                    ..
                },
            ) = (&pair[0], &pair[1])
            else {
                continue;
            };
            let (ta, tb) = (pa.twist(), pb.twist());
            let cos = ta.dot(&tb) / (ta.norm() * tb.norm()).max(1e-300);
            // In line to within 0.002 deg: the velocity change is below what the dense check
            // counts as a jump.
            if pa.is_still() || pb.is_still() || cos > 1.0 - 5e-10 {
                continue;
            }
            let la = pa.twist().fixed_rows::<3>(0).into_owned();
            let lb = pb.twist().fixed_rows::<3>(0).into_owned();
            let moving = la.norm() > 1e-9 && lb.norm() > 1e-9;
            let angle = if moving {
                rad_to_deg(la.angle(&lb))
            } else {
                0.0
            };
            let first = &motions[*a];
            let fly = first.mv.fly.unwrap_or(first.mv.target.span);
            let instruction = &self.mission.instructions[first.index];
            let corner = (moving && angle > 1e-3).then_some(angle);
            let d = messages::corner(fly, corner, pa, motions[*b].mv.target.span, pb);
            self.report(instruction, d);
            return false;
        }
        true
    }
}

/// The motions of the chain from `first` to `last`, each with the events after it.
fn chain_motions<'m>(
    mission: &'m Mission,
    first: usize,
    last: usize,
    steps: &[&'m Step],
) -> Vec<ChainMotion<'m>> {
    let mut motions: Vec<ChainMotion<'m>> = Vec::new();
    let instructions = &mission.instructions;
    for (k, (instruction, step)) in instructions
        .iter()
        .zip(steps)
        .enumerate()
        .take(last + 1)
        .skip(first)
    {
        match (&instruction.kind, *step) {
            (InstructionKind::Move(mv), Step::Move(resolved)) => motions.push(ChainMotion {
                index: k,
                mv,
                resolved,
                after: Vec::new(),
            }),
            (InstructionKind::Suction(on), _) => {
                if let Some(m) = motions.last_mut() {
                    m.after.push((k, EventKind::Suction(*on)));
                }
            }
            (InstructionKind::Log(text), _) => {
                if let Some(m) = motions.last_mut() {
                    m.after.push((k, EventKind::Log(text.clone())));
                }
            }
            _ => {}
        }
    }
    motions
}
