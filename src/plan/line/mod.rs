//! `moveL`: the straight tool line, in two parts.
//!
//! - [`path`]: the line's geometry and the joints along it (IK on one branch at every place,
//!   `q'` and `q''` from the Jacobian), checked for reach, joint limits, singularities and
//!   jumps; no time in it.
//! - [`timing`]: how fast the tool goes along the path, so that neither the linear settings nor
//!   any joint's limits are exceeded anywhere; the timed line is a [`LineProfile`], sampled by
//!   IK at the pose itself.

pub mod path;
pub mod timing;

pub use path::{Along, LINE_SINGULAR, LineError, LinePath};
pub use timing::{LineLimits, LineProfile};
