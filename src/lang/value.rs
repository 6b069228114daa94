//! Values an expression evaluates to, in internal units (mm, rad, s).

use std::fmt;

use super::units::Dim;
use crate::diagnostic::short;
use crate::geometry::{Pose, euler_xyz, rad_to_deg};
use crate::robot::Joints;

/// A block of the scene, by index into `Scene::blocks`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BlockId(pub usize);

/// The value of an expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A plain number.
    Number(f64),
    /// A number with a dimension, in mm, rad and s.
    Quantity(f64, Dim),
    /// A ratio: `80%` is 0.8.
    Ratio(f64),
    /// A pose in the base frame.
    Pose(Pose),
    /// A joint vector, rad.
    Joints(Joints),
    /// A block of the scene.
    Block(BlockId),
    /// A text.
    Text(String),
    /// A procedure parameter while the body is checked without a call: anything computed from
    /// it is unknown, and nothing about it is reported.
    Unknown,
}

impl Value {
    /// What kind of value this is, with an article: `a length`, `a pose`, `joints`.
    pub fn kind(&self) -> String {
        match self {
            Value::Number(_) => "a number".to_string(),
            Value::Quantity(_, dim) => dim.article_name(),
            Value::Ratio(_) => "a ratio".to_string(),
            Value::Pose(_) => "a pose".to_string(),
            Value::Joints(_) => "joints".to_string(),
            Value::Block(_) => "a block".to_string(),
            Value::Text(_) => "a text".to_string(),
            Value::Unknown => "a parameter's value".to_string(),
        }
    }

    /// A plain number or a dimensionless quantity.
    pub fn as_number(&self) -> Option<f64> {
        match *self {
            Value::Number(v) => Some(v),
            Value::Quantity(v, dim) if dim == Dim::NONE => Some(v),
            _ => None,
        }
    }
}

/// The value as a user would write it: `10mm`, `80%`, `p(...)`.
impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{}", short(*v)),
            Value::Quantity(v, dim) => match dim.example_unit() {
                Some(unit) if dim.angle != 0 => write!(f, "{}{unit}", short(rad_to_deg(*v))),
                Some(unit) => write!(f, "{}{unit}", short(*v)),
                None => write!(f, "{} {dim}", short(*v)),
            },
            Value::Ratio(v) => write!(f, "{}%", short(v * 100.0)),
            Value::Pose(p) => {
                let t = p.translation.vector;
                let e = euler_xyz(&p.rotation);
                let c = |v: f64| short(denoise(v));
                write!(
                    f,
                    "p({}, {}, {}, {}, {}, {})",
                    c(t.x),
                    c(t.y),
                    c(t.z),
                    c(rad_to_deg(e.rx)),
                    c(rad_to_deg(e.ry)),
                    c(rad_to_deg(e.rz))
                )
            }
            Value::Joints(q) => {
                let parts: Vec<String> =
                    (q.iter()).map(|v| short(denoise(rad_to_deg(*v)))).collect();
                write!(f, "j({})", parts.join(", "))
            }
            Value::Block(b) => write!(f, "block #{}", b.0),
            Value::Text(t) => write!(f, "{t:?}"),
            Value::Unknown => f.write_str("(known when called)"),
        }
    }
}

/// A pose or joint coordinate with rounding noise (below 1e-9 mm or deg, as in `fk` of a
/// pose a script wrote) taken as 0, so that `p(250, 0, 200, ...)` does not read `9.2e-14`.
fn denoise(v: f64) -> f64 {
    if v.abs() < 1e-9 { 0.0 } else { v }
}
