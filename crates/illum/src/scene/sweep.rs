//! Sweeps: one key of the scene stepped over N frames, each frame an override computed from
//! its index alone, so any slice of frames on any machine gives the same bytes.

use super::Override;
use serde::Deserialize;
use toml::Value;

/// How a sweep steps from FROM to TO.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SweepScale {
    /// FROM + (TO − FROM)·i/(N − 1).
    #[default]
    Linear,
    /// FROM·(TO/FROM)^(i/(N − 1)): even steps in the logarithm, for exponents.
    Log,
}

/// A parsed `--sweep KEY=FROM..TO --frames N`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The key path.
    pub key: String,
    /// The first frame's value(s).
    pub from: Vec<f64>,
    /// The last frame's value(s).
    pub to: Vec<f64>,
    /// Whether FROM and TO are arrays (else single numbers).
    pub array: bool,
    /// N.
    pub frames: u32,
    /// Linear or geometric.
    pub scale: SweepScale,
}

impl Sweep {
    /// Parse `KEY=FROM..TO` (the `--sweep` argument) for `frames` frames.
    ///
    /// ```
    /// use illum::scene::{Sweep, SweepScale};
    /// let s = Sweep::parse("material.white.n=1..200", 5, SweepScale::Log).unwrap();
    /// assert_eq!(s.value(0), toml::Value::Integer(1));
    /// assert_eq!(s.value(4), toml::Value::Integer(200));
    /// // 1·200^(2/4) = √200
    /// assert!((s.value(2).as_float().unwrap() - 200f64.sqrt()).abs() < 1e-12);
    /// let s = Sweep::parse("camera.eye=[0,0,10]..[0,0,20]", 3, SweepScale::Linear).unwrap();
    /// assert_eq!(s.value(1).to_string(), "[0, 0, 15]");
    /// ```
    ///
    /// # Errors
    /// A message naming the argument and what was expected.
    pub fn parse(arg: &str, frames: u32, scale: SweepScale) -> Result<Sweep, String> {
        if frames == 0 {
            return Err(format!(
                "--sweep {arg} --frames 0: expected at least one frame"
            ));
        }
        let usage = "expected KEY=FROM..TO with numbers or arrays of numbers, e.g. material.white.n=1..200 or light.0.position=[-20,20,40]..[20,20,40]";
        let (key, range) = arg
            .split_once('=')
            .ok_or_else(|| format!("--sweep {arg}: {usage}"))?;
        let (from, to) = range
            .split_once("..")
            .ok_or_else(|| format!("--sweep {arg}: no `..`: {usage}"))?;
        let parse = |s: &str| -> Result<(Vec<f64>, bool), String> {
            let v = Value::deserialize(toml::de::ValueDeserializer::new(s.trim()))
                .map_err(|_| format!("--sweep {arg}: `{}` is not a number: {usage}", s.trim()))?;
            let num = |v: &Value| match v {
                Value::Integer(i) => Some(*i as f64),
                Value::Float(x) if x.is_finite() => Some(*x),
                _ => None,
            };
            match &v {
                Value::Array(a) if !a.is_empty() => a
                    .iter()
                    .map(num)
                    .collect::<Option<Vec<f64>>>()
                    .map(|n| (n, true)),
                other => num(other).map(|n| (vec![n], false)),
            }
            .ok_or_else(|| format!("--sweep {arg}: `{}` is not a number: {usage}", s.trim()))
        };
        let (from, fa) = parse(from)?;
        let (to, ta) = parse(to)?;
        if fa != ta || from.len() != to.len() {
            return Err(format!(
                "--sweep {arg}: FROM has {} value(s) and TO {}: expected two numbers or two arrays of one length",
                from.len(),
                to.len()
            ));
        }
        if scale == SweepScale::Log && from.iter().chain(&to).any(|&x| x <= 0.0) {
            return Err(format!(
                "--sweep {arg} --sweep-scale log: expected FROM and TO > 0 (a geometric sweep cannot reach 0 or change sign)"
            ));
        }
        Override::parse(&format!("{key}=0")).map_err(|e| format!("--sweep {arg}: {e}"))?;
        Ok(Sweep {
            key: key.trim().to_owned(),
            from,
            to,
            array: fa,
            frames,
            scale,
        })
    }

    /// Frame `i`'s value, from i, N, FROM and TO alone (the ends exactly FROM and TO). A whole
    /// number is written as a TOML integer, so integer keys can be swept too.
    ///
    /// Linear: FROM + (TO − FROM)·i/(N − 1). Log: FROM·(TO/FROM)^(i/(N − 1)).
    #[must_use]
    pub fn value(&self, i: u32) -> Value {
        let n = self.frames;
        let one = |from: f64, to: f64| -> f64 {
            if i == 0 || n == 1 {
                from
            } else if i == n - 1 {
                to
            } else {
                let (i, m) = (f64::from(i), f64::from(n - 1));
                match self.scale {
                    SweepScale::Linear => from + (to - from) * i / m,
                    SweepScale::Log => from * (to / from).powf(i / m),
                }
            }
        };
        let toml_number = |x: f64| {
            if x.fract() == 0.0 && x.abs() < 9.0e15 {
                Value::Integer(x as i64)
            } else {
                Value::Float(x)
            }
        };
        let values: Vec<Value> = self
            .from
            .iter()
            .zip(&self.to)
            .map(|(&f, &t)| toml_number(one(f, t)))
            .collect();
        if self.array {
            Value::Array(values)
        } else {
            values.into_iter().next().expect("one value")
        }
    }

    /// Parse `A..B` (`--frame-range`): frames A to B inclusive, 0-based, within the sweep.
    ///
    /// ```
    /// use illum::scene::{Sweep, SweepScale};
    /// let s = Sweep::parse("material.white.n=1..200", 8, SweepScale::Log).unwrap();
    /// assert_eq!(s.frame_range("3..5").unwrap(), 3..=5);
    /// assert!(s.frame_range("3..8").is_err());
    /// ```
    ///
    /// # Errors
    /// A message saying what was expected.
    pub fn frame_range(&self, s: &str) -> Result<std::ops::RangeInclusive<u32>, String> {
        let n = self.frames;
        let bad = || {
            format!(
                "--frame-range {s}: expected A..B, two frame indices with A ≤ B ≤ {} (inclusive, 0-based; the sweep has {n} frames)",
                n - 1
            )
        };
        let (a, b) = s.split_once("..").ok_or_else(bad)?;
        let b = b.strip_prefix('=').unwrap_or(b);
        let (a, b): (u32, u32) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b || b >= n {
            return Err(bad());
        }
        Ok(a..=b)
    }
}
