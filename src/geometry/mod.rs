//! Geometry shared by every stage: angles, poses, the XY'Z' Euler convention, and boxes as
//! parry3d solids.
//!
//! Units inside the crate are millimetres and radians. Degrees appear only at the edges
//! (command line, task language), converted by the helpers here.

mod angle;
mod euler;
mod solid;

pub use angle::{deg, rad_to_deg, wrap_to_pi};
pub use euler::{EulerXyz, euler_xyz, pose_from_xyz_euler, rotation_from_euler_xyz};
pub use solid::{
    FOOTPRINT_OVERLAP, Solid, cylinder, hull_contains, signed_distance, to_parry, to_vector, top_of,
};

/// A rigid transform in the base frame: translation in mm, rotation as a unit quaternion.
pub type Pose = nalgebra::Isometry3<f64>;
