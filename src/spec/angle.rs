//! Angles in scene files: plain numbers (radians) or multiples of pi.
//!
//! People think of the configuration angle in pi multiples (`"9pi/10"`, `"0.5pi"`), the
//! code works in radians. [`Angle`] deserialises from either form and always holds
//! radians.

use std::f64::consts::PI;
use std::fmt;

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// An angle in radians, written in a scene file as a number (radians) or as a string
/// multiple of pi: `"pi"`, `"-pi/6"`, `"0.5pi"`, `"9pi/10"`, `"2*pi/3"`, `"0.7 pi"`, `"π/2"`.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default)]
pub struct Angle {
    /// The angle in radians.
    pub rad: f64,
}

impl Angle {
    /// An angle of `rad` radians.
    pub const fn from_rad(rad: f64) -> Self {
        Self { rad }
    }

    /// An angle of `k * pi`.
    pub fn from_pi(k: f64) -> Self {
        Self { rad: k * PI }
    }

    /// The angle in units of pi.
    pub fn as_pi(self) -> f64 {
        self.rad / PI
    }
}

/// Parses `"<coef>pi[/<den>]"` and variants (see [`Angle`]); also plain numbers.
///
/// Returns the angle in radians, or a message saying what was expected.
pub fn parse_angle(text: &str) -> Result<f64, String> {
    let s: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let s = s.replace('π', "pi");
    let bad = || {
        format!(
            "`{text}` is not an angle: write radians (`1.5708`) or a multiple of pi \
             (`\"pi/2\"`, `\"0.5pi\"`, `\"9pi/10\"`, `\"-2*pi/3\"`)"
        )
    };
    if s.is_empty() {
        return Err(bad());
    }
    let Some(pos) = s.find("pi") else {
        return s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(bad);
    };
    let (head, tail) = (&s[..pos], &s[pos + 2..]);
    let head = head.strip_suffix('*').unwrap_or(head);
    let coef = match head {
        "" | "+" => 1.0,
        "-" => -1.0,
        h => h.parse::<f64>().map_err(|_| bad())?,
    };
    let den = if tail.is_empty() {
        1.0
    } else if let Some(d) = tail.strip_prefix('/') {
        d.parse::<f64>().map_err(|_| bad())?
    } else {
        return Err(bad());
    };
    if den == 0.0 {
        return Err(format!("`{text}` divides by zero"));
    }
    let rad = coef * PI / den;
    if rad.is_finite() { Ok(rad) } else { Err(bad()) }
}

impl fmt::Display for Angle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.4} rad ({:.4}pi)", self.rad, self.as_pi())
    }
}

/// The angle grammar of [`parse_angle`] as a regular expression (JSON Schema `pattern`):
/// a plain number, or `[coef][*]pi[/den]` with `π` for `pi`, spaces anywhere.
pub const ANGLE_PATTERN: &str = r"^\s*[+-]?\s*(((\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?)|(((\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?)?\s*\*?\s*(pi|π)\s*(/\s*(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?)?))\s*$";

impl schemars::JsonSchema for Angle {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Angle".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "An angle: a number (radians) or a string multiple of pi (\"pi\", \"-pi/6\", \"0.5pi\", \"9pi/10\", \"2*pi/3\", \"π/2\").",
            "anyOf": [
                { "type": "number" },
                { "type": "string", "pattern": ANGLE_PATTERN }
            ]
        })
    }
}

impl Serialize for Angle {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.rad)
    }
}

impl<'de> Deserialize<'de> for Angle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Angle;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an angle: radians as a number, or a pi multiple such as \"9pi/10\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Angle, E> {
                if v.is_finite() {
                    Ok(Angle::from_rad(v))
                } else {
                    Err(E::custom(format!("angle {v} is not finite")))
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Angle, E> {
                Ok(Angle::from_rad(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Angle, E> {
                Ok(Angle::from_rad(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Angle, E> {
                parse_angle(v).map(Angle::from_rad).map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pi_forms() {
        let cases = [
            ("pi", PI),
            ("-pi", -PI),
            ("pi/2", PI / 2.0),
            ("0.5pi", 0.5 * PI),
            ("9pi/10", 0.9 * PI),
            ("2*pi/3", 2.0 * PI / 3.0),
            ("-pi/6", -PI / 6.0),
            ("0.7 pi", 0.7 * PI),
            ("π/2", PI / 2.0),
            ("1.25", 1.25),
        ];
        for (text, want) in cases {
            let got = parse_angle(text).unwrap();
            assert!((got - want).abs() < 1e-15, "{text}: {got} != {want}");
        }
    }

    #[test]
    fn rejects_garbage() {
        for text in ["", "pie", "pi/0", "2pi3", "x", "pi/", "nan", "inf", "1e400"] {
            assert!(parse_angle(text).is_err(), "{text} should be rejected");
        }
    }
}
