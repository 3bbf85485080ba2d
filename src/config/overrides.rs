//! Typed overrides of a configuration: one API for `--set`, the Dakota driver, the dispersion
//! study and the reproduction.
//!
//! An [`Override`] is a [`Key`] (a dotted path whose first part is a section of the schema)
//! and a typed [`Value`]. `--set key=value` text is parsed into one once, at the command-line
//! edge ([`Override::parse`]); code builds them from numbers ([`Override::number`]), so no
//! value travels as text. [`RawConfig::apply`] sets them on an already parsed configuration,
//! which the deserialisation then checks field by field (unknown keys are refused by name,
//! wrong types say what was expected). Setting one of a pair of alternative keys
//! ([`ALTERNATIVE_KEYS`]) removes the other.

use std::fmt;

use super::RawConfig;
use crate::error::ConfigError;

/// Pairs of keys of which a configuration gives one: (`lattice.mass`, `lattice.density`), …
pub const ALTERNATIVE_KEYS: &[(&str, &str)] = &[
    ("mass", "density"),
    ("inertia", "inertia_ratio"),
    ("stiffness_ratio", "shear_stiffness"),
];

/// The top-level sections (and keys) of a configuration.
pub const SECTIONS: &[&str] = &[
    "version",
    "lattice",
    "boundary",
    "damping",
    "time",
    "source",
    "receivers",
    "output",
    "analysis",
    "dakota",
];

/// A configuration key such as `lattice.stiffness_ratio`: non-empty parts, the first one a
/// section of the schema. Whether the rest names a field is checked when it is applied.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Key {
    parts: Vec<String>,
}

impl Key {
    /// Parse `a.b.c`. The error message says what is wrong (for [`ConfigError::Override`]).
    pub fn parse(text: &str) -> Result<Key, String> {
        let text = text.trim();
        let parts: Vec<String> = text.split('.').map(|p| p.trim().to_string()).collect();
        if text.is_empty() || parts.iter().any(String::is_empty) {
            return Err("empty key".into());
        }
        if !SECTIONS.contains(&parts[0].as_str()) {
            return Err(format!(
                "unknown section `{}`; allowed: {}",
                parts[0],
                SECTIONS.join(", ")
            ));
        }
        Ok(Key { parts })
    }

    /// The parts of the path.
    pub fn parts(&self) -> &[String] {
        &self.parts
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.parts.join("."))
    }
}

/// A typed value of an override.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Float(f64),
    Integer(i64),
    Bool(bool),
    Text(String),
    /// An array or inline table, e.g. `receivers.points = [[1.0, -2.0]]`.
    Toml(toml::Value),
}

impl From<f64> for Value {
    fn from(x: f64) -> Value {
        Value::Float(x)
    }
}
impl From<i64> for Value {
    fn from(x: i64) -> Value {
        Value::Integer(x)
    }
}
impl From<bool> for Value {
    fn from(x: bool) -> Value {
        Value::Bool(x)
    }
}
impl From<&str> for Value {
    fn from(x: &str) -> Value {
        Value::Text(x.into())
    }
}

impl Value {
    /// Parse override text as TOML (number, bool, string, array, inline table); anything that
    /// does not parse is taken as a string.
    pub fn parse(text: &str) -> Value {
        let text = text.trim();
        match toml::from_str::<toml::Table>(&format!("v = {text}")) {
            Ok(mut t) => match t.remove("v") {
                Some(toml::Value::Float(x)) => Value::Float(x),
                Some(toml::Value::Integer(i)) => Value::Integer(i),
                Some(toml::Value::Boolean(b)) => Value::Bool(b),
                Some(toml::Value::String(s)) => Value::Text(s),
                Some(v) => Value::Toml(v),
                None => Value::Text(text.into()),
            },
            Err(_) => Value::Text(text.into()),
        }
    }

    fn to_toml(&self) -> toml::Value {
        match self {
            Value::Float(x) => toml::Value::Float(*x),
            Value::Integer(i) => toml::Value::Integer(*i),
            Value::Bool(b) => toml::Value::Boolean(*b),
            Value::Text(s) => toml::Value::String(s.clone()),
            Value::Toml(v) => v.clone(),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Float(x) => write!(f, "{x:?}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Text(s) => write!(f, "{s:?}"),
            Value::Toml(v) => write!(f, "{v}"),
        }
    }
}

/// `key = value` on a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: Key,
    pub value: Value,
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

impl Override {
    /// Parse `--set` text `key=value` (the value as in [`Value::parse`]).
    pub fn parse(assignment: &str) -> Result<Override, ConfigError> {
        let err = |m: String| ConfigError::Override {
            assignment: assignment.into(),
            message: m,
        };
        let (key, val) = assignment
            .split_once('=')
            .ok_or_else(|| err("expected key=value".into()))?;
        Ok(Override {
            key: Key::parse(key).map_err(err)?,
            value: Value::parse(val),
        })
    }

    /// Parse many `--set` texts.
    pub fn parse_all(assignments: &[String]) -> Result<Vec<Override>, ConfigError> {
        assignments.iter().map(|a| Override::parse(a)).collect()
    }

    /// `key = value` for a key written in code.
    pub fn new(key: &str, value: impl Into<Value>) -> Result<Override, ConfigError> {
        let value = value.into();
        Ok(Override {
            key: Key::parse(key).map_err(|m| ConfigError::Override {
                assignment: format!("{key}={value}"),
                message: m,
            })?,
            value,
        })
    }

    /// `key = x` for an already parsed key.
    pub fn number(key: &Key, x: f64) -> Override {
        Override {
            key: key.clone(),
            value: Value::Float(x),
        }
    }

    /// Set it in a TOML tree, creating tables on the way.
    pub(super) fn set_in(&self, root: &mut toml::Value) -> Result<(), ConfigError> {
        let parts = self.key.parts();
        let mut cur = root;
        for (n, part) in parts.iter().enumerate() {
            let table = cur.as_table_mut().ok_or_else(|| ConfigError::Override {
                assignment: self.to_string(),
                message: "the path goes through a non-table value".into(),
            })?;
            if n + 1 == parts.len() {
                for (a, b) in ALTERNATIVE_KEYS {
                    if part == a {
                        table.remove(*b);
                    } else if part == b {
                        table.remove(*a);
                    }
                }
                table.insert(part.clone(), self.value.to_toml());
                return Ok(());
            }
            cur = table
                .entry(part.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        }
        Ok(())
    }
}

impl RawConfig {
    /// Apply overrides in order; `source_name` names the configuration in messages. On an
    /// error `self` is unchanged.
    pub fn apply(&mut self, overrides: &[Override], source_name: &str) -> Result<(), ConfigError> {
        if overrides.is_empty() {
            return Ok(());
        }
        let mut tree = toml::Value::try_from(&*self).map_err(|e| ConfigError::Parse {
            source_name: source_name.into(),
            message: e.to_string(),
        })?;
        for o in overrides {
            o.set_in(&mut tree)?;
        }
        *self = super::from_tree(tree, source_name)?;
        Ok(())
    }

    /// A copy with the overrides applied.
    pub fn with(
        &self,
        overrides: &[Override],
        source_name: &str,
    ) -> Result<RawConfig, ConfigError> {
        let mut raw = self.clone();
        raw.apply(overrides, source_name)?;
        Ok(raw)
    }
}
