//! Where each block is over time: the world followed through the suction switches by the same
//! rules as the dense check ([`World::switch_suction`], the cup at the flange), kept as spans
//! standing at a pose or held at a grip.

use nalgebra::Isometry3;

use super::data::{self, BlockSpan, BlockTrack};
use crate::robot::SuctionCup;
use crate::world::{BlockState, World};

/// A switch of the suction, and where the flange is when it happens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch {
    /// When, s.
    pub t: f64,
    /// On or off.
    pub on: bool,
    /// The flange (DH frame 6) then.
    pub flange: Isometry3<f64>,
}

/// Where a block is during a span.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Placement {
    /// Standing, its bottom-face pose.
    Standing(Isometry3<f64>),
    /// In the cup, its bottom-face pose in the flange frame.
    Held(Isometry3<f64>),
}

/// Every block's spans, from a start world and the switches after it.
#[derive(Clone, Debug)]
pub struct Timeline {
    /// The blocks as they start (names and sizes).
    blocks: Vec<BlockState>,
    /// Per block, each span's start and placement, in time order.
    spans: Vec<Vec<(f64, Placement)>>,
}

impl Timeline {
    /// Follows `start` from time `t0` through `switches` (in time order).
    pub fn new(start: &World, t0: f64, switches: &[Switch], cup: &SuctionCup) -> Timeline {
        let mut world = start.clone();
        let mut spans: Vec<Vec<(f64, Placement)>> = (0..world.blocks.len())
            .map(|i| vec![(t0, placement(&world, i))])
            .collect();
        for s in switches {
            world.switch_suction(s.on, &s.flange, cup);
            for (i, list) in spans.iter_mut().enumerate() {
                let now = placement(&world, i);
                if list.last().is_none_or(|(_, p)| *p != now) {
                    list.push((s.t, now));
                }
            }
        }
        Timeline {
            blocks: start.blocks.clone(),
            spans,
        }
    }

    /// The blocks at `t`, with the flange at `flange`, and the one the cup holds.
    pub fn at(&self, t: f64, flange: &Isometry3<f64>) -> (Vec<BlockState>, Option<usize>) {
        let mut held = None;
        let blocks = (self.blocks.iter().zip(&self.spans).enumerate())
            .map(|(i, (block, spans))| {
                let current = spans.iter().rev().find(|(from, _)| *from <= t);
                let pose = match current.or(spans.first()).map(|(_, p)| *p) {
                    Some(Placement::Held(grip)) => {
                        held = Some(i);
                        flange * grip
                    }
                    Some(Placement::Standing(pose)) => pose,
                    None => block.pose,
                };
                BlockState {
                    pose,
                    ..block.clone()
                }
            })
            .collect();
        (blocks, held)
    }

    /// The blocks as the page is given them.
    pub fn tracks(&self) -> Vec<BlockTrack> {
        (self.blocks.iter().zip(&self.spans))
            .map(|(block, spans)| BlockTrack {
                name: block.name.clone(),
                size: data::point(&block.size),
                states: (spans.iter())
                    .map(|(t, p)| {
                        let (held, pose) = match p {
                            Placement::Held(grip) => (true, grip),
                            Placement::Standing(pose) => (false, pose),
                        };
                        BlockSpan {
                            t: data::time(*t),
                            held,
                            pose: data::pose(pose),
                        }
                    })
                    .collect(),
            })
            .collect()
    }
}

/// Where block `i` of `world` is.
fn placement(world: &World, i: usize) -> Placement {
    match world.held {
        Some(h) if h.block == i => Placement::Held(h.grip),
        _ => Placement::Standing(
            world
                .blocks
                .get(i)
                .map_or_else(Isometry3::identity, |b| b.pose),
        ),
    }
}
