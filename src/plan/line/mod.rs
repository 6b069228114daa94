//! `moveL`: the straight tool line, in two parts.
//!
//! - [`path`]: the line's geometry and the joints along it (IK on one branch at every place,
//!   `q'` and `q''` from the Jacobian), checked for reach, joint limits, singularities and
//!   jumps; no time in it.
//! - [`timing`]: how fast the tool goes along the path, so that neither the linear settings nor
//!   any joint's speed, acceleration or jerk limit is exceeded anywhere; the timed line is a
//!   [`LineProfile`], sampled by IK at the pose itself. Where the joints bind it uses
//!   [`phase_plane`] (the time-optimal speed along the path without a jerk limit) and
//!   [`jerk`] (that profile averaged over a window, so that its acceleration ramps).

pub mod jerk;
pub mod path;
pub mod phase_plane;
pub mod timing;

pub use path::{Along, LINE_SINGULAR, LineError, LinePath, LineSample};
pub use timing::{LineLimits, LineProfile};
