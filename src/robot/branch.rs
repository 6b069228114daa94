//! IK branch labels: which of the (up to) eight closed-form solutions a joint state is on.
//!
//! The labels follow the three sign choices of the closed-form solution, so a motion that stays
//! clear of singularities never changes label. Their geometric meaning, for the ZJU-I:
//!
//! - **shoulder** `left` / `right`: seen from behind the arm, looking from joint 1's axis toward
//!   the wrist centre (the origin of frame 5), the upper arm (joint 2 to joint 3, offset 54 mm
//!   from the base axis) lies left or right of that line. `right` is the usual configuration,
//!   the arm facing its target; `left` turns joint 1 half a turn and reaches back over the
//!   shoulder.
//! - **elbow** `up` / `down`: the elbow (joint 3's axis) lies above or below the line from the
//!   shoulder (joint 2's axis) to the wrist (joint 4's axis) while the arm reaches toward the side
//!   it faces. Facing the target, `up` is joint 3 positive.
//! - **wrist** `noflip` / `flip`: joint 5 within ±90 deg of its zero (`noflip`), or beyond, the
//!   wrist turned over (`flip`); the two wrist solutions differ by mirroring joint 5 and turning
//!   joints 4 and 6 by half a turn.

use std::fmt;

/// Which side of the base the upper arm is on (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Shoulder {
    /// Upper arm left of the line from the base to the wrist centre.
    Left,
    /// Upper arm right of that line (the ZJU-I's usual configuration).
    Right,
}

/// Whether the elbow is above or below the shoulder-wrist line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Elbow {
    /// Elbow above the line from shoulder to wrist.
    Up,
    /// Elbow below it.
    Down,
}

/// Whether the wrist is turned over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Wrist {
    /// Joint 5 within ±90 deg of zero.
    NoFlip,
    /// Joint 5 beyond ±90 deg.
    Flip,
}

/// The branch of an IK solution: one choice per sign of the closed form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Branch {
    /// Shoulder side.
    pub shoulder: Shoulder,
    /// Elbow side.
    pub elbow: Elbow,
    /// Wrist turn.
    pub wrist: Wrist,
}

/// Which singularities a solution lies on (within the IK's tolerance). On a singularity two
/// branches meet, so the solution belongs to both labels of that part.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Singularities {
    /// The wrist centre is at the shoulder's minimum radius: both shoulder solutions coincide.
    pub shoulder: bool,
    /// The elbow is stretched or folded flat: `up` and `down` coincide.
    pub elbow: bool,
    /// Joint 6's axis is parallel to joints 2-4: only `q4 + q6` (or `q4 - q6`) is determined.
    pub wrist: bool,
}

impl Singularities {
    /// Whether the solution lies on any singularity.
    pub fn any(self) -> bool {
        self.shoulder || self.elbow || self.wrist
    }

    /// The names of the singularities, e.g. `["elbow", "wrist"]`.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        [
            (self.shoulder, "shoulder"),
            (self.elbow, "elbow"),
            (self.wrist, "wrist"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
    }
}

impl Branch {
    /// All eight branches.
    pub const ALL: [Branch; 8] = {
        let mut all = [Branch {
            shoulder: Shoulder::Left,
            elbow: Elbow::Up,
            wrist: Wrist::NoFlip,
        }; 8];
        let mut k = 0;
        while k < 8 {
            all[k] = Branch {
                shoulder: if k & 4 == 0 {
                    Shoulder::Left
                } else {
                    Shoulder::Right
                },
                elbow: if k & 2 == 0 { Elbow::Up } else { Elbow::Down },
                wrist: if k & 1 == 0 {
                    Wrist::NoFlip
                } else {
                    Wrist::Flip
                },
            };
            k += 1;
        }
        all
    };

    /// Whether a solution with this branch and these singularities can be called `wanted`:
    /// on a singularity both labels of that part apply.
    pub fn matches(self, wanted: Branch, singular: Singularities) -> bool {
        (singular.shoulder || self.shoulder == wanted.shoulder)
            && (singular.elbow || self.elbow == wanted.elbow)
            && (singular.wrist || self.wrist == wanted.wrist)
    }
}

impl Branch {
    /// Whether two states can be on one branch: each part agrees, or one of them lies on that
    /// part's singularity (where both labels meet).
    pub fn compatible(self, own: Singularities, other: Branch, others: Singularities) -> bool {
        (own.shoulder || others.shoulder || self.shoulder == other.shoulder)
            && (own.elbow || others.elbow || self.elbow == other.elbow)
            && (own.wrist || others.wrist || self.wrist == other.wrist)
    }
}

impl Shoulder {
    /// The other side.
    #[must_use]
    pub fn other(self) -> Shoulder {
        match self {
            Shoulder::Left => Shoulder::Right,
            Shoulder::Right => Shoulder::Left,
        }
    }
}

impl fmt::Display for Shoulder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Shoulder::Left => "left",
            Shoulder::Right => "right",
        })
    }
}

impl fmt::Display for Elbow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Elbow::Up => "up",
            Elbow::Down => "down",
        })
    }
}

impl fmt::Display for Wrist {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Wrist::NoFlip => "noflip",
            Wrist::Flip => "flip",
        })
    }
}

/// `left/up/noflip`: the three labels in the order `conf(...)` takes them.
impl fmt::Display for Branch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}/{}", self.shoulder, self.elbow, self.wrist)
    }
}
