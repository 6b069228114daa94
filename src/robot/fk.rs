//! Forward kinematics: joints to the tool pose and every link frame.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::model::{DOF, Joints, Robot};

/// Every frame of the arm at one joint state, in the base frame.
///
/// `frames[0]` is the base, `frames[i]` is DH frame `i` (so `frames[6]` is the flange, the
/// suction-cup tip of the ZJU-I), and `tool` is the tool point. The axis of joint `i` is the z
/// axis of `frames[i - 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkFrames {
    /// Base frame and DH frames 1 to 6.
    pub frames: [Isometry3<f64>; DOF + 1],
    /// The tool frame (frame 6 composed with the robot's tool offset).
    pub tool: Isometry3<f64>,
}

impl Robot {
    /// The transform from DH frame `i` to frame `i + 1` (`i` 0-based) at joint value `q`.
    ///
    /// One `sin_cos` of the half angle gives both the quaternion of `Rz(theta)` and, by the
    /// double-angle formulas, the cosine and sine the translation needs.
    #[inline]
    pub fn link_transform(&self, i: usize, q: f64) -> Isometry3<f64> {
        let link = &self.dh()[i];
        let theta = q + link.theta_offset;
        let (sh, ch) = (0.5 * theta).sin_cos();
        let (s, c) = (2.0 * sh * ch, (ch - sh) * (ch + sh));
        let rz = UnitQuaternion::new_unchecked(Quaternion::new(ch, 0.0, 0.0, sh));
        Isometry3::from_parts(
            Translation3::new(link.a * c, link.a * s, link.d),
            rz * self.twist[i],
        )
    }

    /// The flange pose (DH frame 6) at `q`.
    pub fn flange(&self, q: &Joints) -> Isometry3<f64> {
        (0..DOF).fold(Isometry3::identity(), |t, i| {
            t * self.link_transform(i, q[i])
        })
    }

    /// The tool pose at `q`.
    pub fn fk(&self, q: &Joints) -> Isometry3<f64> {
        self.flange(q) * self.tool()
    }

    /// Every link frame at `q` (for collision checks and drawing).
    pub fn link_frames(&self, q: &Joints) -> LinkFrames {
        let mut frames = [Isometry3::identity(); DOF + 1];
        for i in 0..DOF {
            frames[i + 1] = frames[i] * self.link_transform(i, q[i]);
        }
        LinkFrames {
            frames,
            tool: frames[DOF] * self.tool(),
        }
    }
}
