//! Units and dimensions: every quantity is a number in mm, rad and s with its dimension.

use std::fmt;

/// Exponents of length, angle and time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dim {
    /// Power of length (mm).
    pub length: i8,
    /// Power of angle (rad).
    pub angle: i8,
    /// Power of time (s).
    pub time: i8,
}

impl Dim {
    /// No dimension: a plain number.
    pub const NONE: Dim = Dim::new(0, 0, 0);
    /// A length.
    pub const LENGTH: Dim = Dim::new(1, 0, 0);
    /// An angle.
    pub const ANGLE: Dim = Dim::new(0, 1, 0);
    /// A duration.
    pub const TIME: Dim = Dim::new(0, 0, 1);
    /// A linear speed.
    pub const LINEAR_SPEED: Dim = Dim::new(1, 0, -1);
    /// A linear acceleration.
    pub const LINEAR_ACCEL: Dim = Dim::new(1, 0, -2);
    /// An angular speed.
    pub const ANGULAR_SPEED: Dim = Dim::new(0, 1, -1);
    /// An angular acceleration.
    pub const ANGULAR_ACCEL: Dim = Dim::new(0, 1, -2);
    /// An angular jerk.
    pub const ANGULAR_JERK: Dim = Dim::new(0, 1, -3);

    /// A dimension from exponents.
    pub const fn new(length: i8, angle: i8, time: i8) -> Dim {
        Dim {
            length,
            angle,
            time,
        }
    }

    /// The dimension of a product.
    #[must_use]
    pub fn times(self, other: Dim) -> Dim {
        Dim::new(
            self.length.saturating_add(other.length),
            self.angle.saturating_add(other.angle),
            self.time.saturating_add(other.time),
        )
    }

    /// The dimension of a quotient.
    #[must_use]
    pub fn over(self, other: Dim) -> Dim {
        Dim::new(
            self.length.saturating_sub(other.length),
            self.angle.saturating_sub(other.angle),
            self.time.saturating_sub(other.time),
        )
    }

    /// `a length`, `an angular speed`, or a formula such as `mm*s` for the others.
    pub fn article_name(self) -> String {
        let named = [
            (Dim::NONE, "a number"),
            (Dim::LENGTH, "a length"),
            (Dim::ANGLE, "an angle"),
            (Dim::TIME, "a duration"),
            (Dim::LINEAR_SPEED, "a linear speed"),
            (Dim::LINEAR_ACCEL, "a linear acceleration"),
            (Dim::ANGULAR_SPEED, "an angular speed"),
            (Dim::ANGULAR_ACCEL, "an angular acceleration"),
            (Dim::ANGULAR_JERK, "an angular jerk"),
        ];
        if let Some((_, name)) = named.iter().find(|(d, _)| *d == self) {
            return (*name).to_string();
        }
        format!("a quantity in {self}")
    }

    /// The units a bare number `n` may have been meant in where this dimension belongs, the
    /// likelier first, for help lines: a duration in seconds or milliseconds (`wait 300` is as
    /// likely 300 ms as 5 min; below 1 only seconds, above 3600 only milliseconds), an angle in degrees, or radians when within a turn; every other
    /// dimension its one usual unit ([`Dim::example_unit`]).
    pub fn likely_units(self, n: f64) -> Vec<&'static str> {
        if self == Dim::TIME {
            // Less than a millisecond is no duration to write in ms; more than an hour in
            // seconds, no duration a script waits (a wait may take at most a day).
            let n = n.abs();
            if n < 1.0 {
                vec!["s"]
            } else if n > 3600.0 {
                vec!["ms"]
            } else {
                vec!["s", "ms"]
            }
        } else if self == Dim::ANGLE && n.abs() <= std::f64::consts::TAU {
            vec!["deg", "rad"]
        } else {
            self.example_unit().into_iter().collect()
        }
    }

    /// The unit a bare number would need to become this dimension, for help lines.
    pub fn example_unit(self) -> Option<&'static str> {
        Some(match self {
            d if d == Dim::LENGTH => "mm",
            d if d == Dim::ANGLE => "deg",
            d if d == Dim::TIME => "s",
            d if d == Dim::LINEAR_SPEED => "mm/s",
            d if d == Dim::LINEAR_ACCEL => "mm/s^2",
            d if d == Dim::ANGULAR_SPEED => "deg/s",
            d if d == Dim::ANGULAR_ACCEL => "deg/s^2",
            d if d == Dim::ANGULAR_JERK => "deg/s^3",
            _ => return None,
        })
    }
}

/// `mm^2*s^-1`-style formula.
impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (power, symbol) in [(self.length, "mm"), (self.angle, "rad"), (self.time, "s")] {
            match power {
                0 => {}
                1 => parts.push(symbol.to_string()),
                p => parts.push(format!("{symbol}^{p}")),
            }
        }
        if parts.is_empty() {
            f.write_str("1")
        } else {
            f.write_str(&parts.join("*"))
        }
    }
}

/// A unit written after a number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Unit {
    Mm,
    Cm,
    M,
    Deg,
    Rad,
    S,
    Ms,
    MmPerS,
    CmPerS,
    MPerS,
    MmPerS2,
    CmPerS2,
    MPerS2,
    DegPerS,
    RadPerS,
    DegPerS2,
    RadPerS2,
    DegPerS3,
    RadPerS3,
    /// `%`: a ratio, not a dimension.
    Percent,
}

impl Unit {
    /// Every unit with its symbol, as the grammar spells it.
    pub const ALL: [(Unit, &'static str); 20] = [
        (Unit::Mm, "mm"),
        (Unit::Cm, "cm"),
        (Unit::M, "m"),
        (Unit::Deg, "deg"),
        (Unit::Rad, "rad"),
        (Unit::S, "s"),
        (Unit::Ms, "ms"),
        (Unit::MmPerS, "mm/s"),
        (Unit::CmPerS, "cm/s"),
        (Unit::MPerS, "m/s"),
        (Unit::MmPerS2, "mm/s^2"),
        (Unit::CmPerS2, "cm/s^2"),
        (Unit::MPerS2, "m/s^2"),
        (Unit::DegPerS, "deg/s"),
        (Unit::RadPerS, "rad/s"),
        (Unit::DegPerS2, "deg/s^2"),
        (Unit::RadPerS2, "rad/s^2"),
        (Unit::DegPerS3, "deg/s^3"),
        (Unit::RadPerS3, "rad/s^3"),
        (Unit::Percent, "%"),
    ];

    /// The unit spelled `symbol`.
    pub fn from_symbol(symbol: &str) -> Option<Unit> {
        Unit::ALL
            .iter()
            .find(|(_, s)| *s == symbol)
            .map(|(u, _)| *u)
    }

    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        Unit::ALL
            .iter()
            .find(|(u, _)| *u == self)
            .map_or("?", |(_, s)| *s)
    }

    /// The dimension of the unit (`%` has none).
    pub fn dim(self) -> Dim {
        match self {
            Unit::Mm | Unit::Cm | Unit::M => Dim::LENGTH,
            Unit::Deg | Unit::Rad => Dim::ANGLE,
            Unit::S | Unit::Ms => Dim::TIME,
            Unit::MmPerS | Unit::CmPerS | Unit::MPerS => Dim::LINEAR_SPEED,
            Unit::MmPerS2 | Unit::CmPerS2 | Unit::MPerS2 => Dim::LINEAR_ACCEL,
            Unit::DegPerS | Unit::RadPerS => Dim::ANGULAR_SPEED,
            Unit::DegPerS2 | Unit::RadPerS2 => Dim::ANGULAR_ACCEL,
            Unit::DegPerS3 | Unit::RadPerS3 => Dim::ANGULAR_JERK,
            Unit::Percent => Dim::NONE,
        }
    }

    /// Factor to the internal unit (mm, rad, s; `%` to a fraction).
    pub fn scale(self) -> f64 {
        let deg = std::f64::consts::PI / 180.0;
        match self {
            Unit::Mm
            | Unit::MmPerS
            | Unit::MmPerS2
            | Unit::Rad
            | Unit::RadPerS
            | Unit::RadPerS2
            | Unit::RadPerS3
            | Unit::S => 1.0,
            Unit::Cm | Unit::CmPerS | Unit::CmPerS2 => 10.0,
            Unit::M | Unit::MPerS | Unit::MPerS2 => 1000.0,
            Unit::Deg | Unit::DegPerS | Unit::DegPerS2 | Unit::DegPerS3 => deg,
            Unit::Ms => 1e-3,
            Unit::Percent => 0.01,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bare_number_is_offered_every_likely_unit() {
        // 300 is as likely milliseconds as seconds (5 min).
        assert_eq!(Dim::TIME.likely_units(300.0), ["s", "ms"]);
        assert_eq!(Dim::TIME.likely_units(2.0), ["s", "ms"]);
        // 0.3 ms is no duration to mean, nor 100000 s (27 h) one to wait.
        assert_eq!(Dim::TIME.likely_units(0.3), ["s"]);
        assert_eq!(Dim::TIME.likely_units(100_000.0), ["ms"]);
        // Radians only for an angle within a turn.
        assert_eq!(Dim::ANGLE.likely_units(1.5), ["deg", "rad"]);
        assert_eq!(Dim::ANGLE.likely_units(90.0), ["deg"]);
        assert_eq!(Dim::LENGTH.likely_units(50.0), ["mm"]);
        assert!(Dim::NONE.likely_units(1.0).is_empty());
    }

    #[test]
    fn symbols_round_trip_and_scale() {
        for (unit, symbol) in Unit::ALL {
            assert_eq!(Unit::from_symbol(symbol), Some(unit));
            assert_eq!(unit.symbol(), symbol);
        }
        assert!((Unit::Cm.scale() * 2.5 - 25.0).abs() < 1e-12);
        assert_eq!(Dim::LENGTH.over(Dim::TIME), Dim::LINEAR_SPEED);
        assert_eq!(Dim::LENGTH.times(Dim::LENGTH).to_string(), "mm^2");
        assert_eq!(Dim::LINEAR_SPEED.article_name(), "a linear speed");
    }
}
