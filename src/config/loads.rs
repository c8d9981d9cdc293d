//! Loads beyond the pulse (MODEL.md section 8): `tension.*`, pulling the sample apart at a
//! constant strain rate between grips.

use serde::{Deserialize, Serialize};

use crate::error::{num, Error, Result};

/// Largest strain rate accepted, 1/s.
pub const MAX_STRAIN_RATE: f64 = 1e9;

/// The axis a tension test pulls along.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Along the rows: the grips are the first and last particle of every row.
    X,
    /// Across the rows: the grips are row 0 and the last row (on fcc, of every layer).
    #[default]
    Y,
    /// On the fcc lattice, across the layers: the grips are layer 0 and the last layer.
    Z,
}

impl Axis {
    /// 0, 1 or 2 for x, y or z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// `tension.*`: grips on the outermost row (or column) on each side of `axis` move apart
/// at `strain_rate`, from the affine velocity field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensionConfig {
    /// The axis pulled along.
    #[serde(default)]
    pub axis: Axis,
    /// Engineering strain rate of the grips' separation, 1/s.
    pub strain_rate: f64,
}

impl TensionConfig {
    /// Range checks.
    pub fn validate(&self) -> Result<()> {
        let r = self.strain_rate;
        if !(r.is_finite() && r > 0.0 && r <= MAX_STRAIN_RATE) {
            return Err(Error::config(
                "tension.strain_rate",
                format!(
                    "must be > 0 and at most {MAX_STRAIN_RATE:e} 1/s, got {}",
                    num(r)
                ),
            ));
        }
        Ok(())
    }
}

/// Longest stage name.
pub const MAX_STAGE_NAME: usize = 40;
/// Most stages a run may have.
pub const MAX_STAGES: usize = 64;

/// One entry of `stages`: a load run for `steps` steps on the sample as the stage before
/// left it. A load it does not name is off in it; a stage with none is a relaxation
/// (damped if `damping` is given).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageConfig {
    /// Steps of the stage, at least 1.
    pub steps: u32,
    /// A label for outputs; default `stage<k>`.
    #[serde(default)]
    pub name: Option<String>,
    /// A pulse, timed from the stage's start.
    #[serde(default)]
    pub impact: Option<super::ImpactConfig>,
    /// A tension test, timed from the stage's start; the centre-of-mass velocity is
    /// removed first.
    #[serde(default)]
    pub tension: Option<TensionConfig>,
    /// A projectile, starting at the stage's start just out of reach of the top face; it
    /// is taken away when the stage ends.
    #[serde(default)]
    pub projectile: Option<ProjectileConfig>,
    /// Viscous damping rate, 1/s (relative to the affine field of the stage's tension).
    #[serde(default)]
    pub damping: f64,
}

impl StageConfig {
    /// Range checks of stage `k`.
    pub fn validate(&self, k: usize, dt: f64, kind: super::LatticeKind) -> Result<()> {
        if self.steps == 0 {
            return Err(Error::config(
                format!("stages.{k}.steps"),
                "must be at least 1, got 0",
            ));
        }
        if let Some(n) = &self.name {
            let ok = (1..=MAX_STAGE_NAME).contains(&n.len())
                && n.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok {
                return Err(Error::config(
                    format!("stages.{k}.name"),
                    format!("must be 1-{MAX_STAGE_NAME} letters, digits, '_' or '-', got {n:?}"),
                ));
            }
        }
        let g = self.damping;
        if !(g.is_finite() && g >= 0.0 && g * dt < 1.0) {
            return Err(Error::config(
                format!("stages.{k}.damping"),
                format!("must be >= 0 1/s with damping * run.dt < 1, got {}", num(g)),
            ));
        }
        if let Some(t) = &self.tension {
            t.validate()
                .map_err(|e| prefix(e, &format!("stages.{k}.")))?;
        }
        if let Some(p) = &self.projectile {
            p.validate(kind)
                .map_err(|e| prefix(e, &format!("stages.{k}.")))?;
        }
        Ok(())
    }
}

/// `e` with its key put under `prefix`.
pub fn prefix(e: Error, prefix: &str) -> Error {
    match e {
        Error::Config { key, msg } => Error::Config {
            key: format!("{prefix}{key}"),
            msg,
        },
        other => other,
    }
}

/// `projectile.*`: a rigid disc that strikes the top face (row 0) from outside.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectileConfig {
    /// Radius, r0.
    pub radius: f64,
    /// Mass, kg; give this or `density`.
    #[serde(default)]
    pub mass: Option<f64>,
    /// Density, kg/m^3 (the disc is r0 thick, as the sample); give this or `mass`.
    #[serde(default)]
    pub density: Option<f64>,
    /// Speed, m/s.
    pub speed: f64,
    /// Angle of the velocity from the surface normal, degrees, in (-90, 90).
    #[serde(default)]
    pub angle: f64,
    /// The face it strikes: `top` (row 0, the default), `bottom`, `left` or `right`.
    #[serde(default, skip_serializing_if = "super::Edge::is_top")]
    pub edge: super::Edge,
    /// On the top or bottom face: the column position (r0) the strike is aimed at; null =
    /// the middle.
    #[serde(default)]
    pub x: Option<f64>,
    /// On the left or right face: the position down the face (r0 from row 0) the strike
    /// is aimed at; null = the middle (on fcc also on layer 0 or the last: across the
    /// rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// On fcc's left or right face: the depth (r0 from layer 0) the strike is aimed at;
    /// null = the middle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
}

impl ProjectileConfig {
    /// Range checks, on a lattice of `kind`.
    pub fn validate(&self, kind: super::LatticeKind) -> Result<()> {
        let pos = |key: &str, v: f64, max: f64| {
            if v.is_finite() && v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(Error::config(
                    key,
                    format!("must be > 0 and at most {max:e}, got {}", num(v)),
                ))
            }
        };
        pos("projectile.radius", self.radius, 1e6)?;
        pos("projectile.speed", self.speed, 1e5)?;
        match (self.mass, self.density) {
            (Some(m), None) => pos("projectile.mass", m, 1e6)?,
            (None, Some(d)) => pos("projectile.density", d, 1e6)?,
            _ => {
                return Err(Error::config(
                    "projectile.mass",
                    "give exactly one of projectile.mass (kg) and projectile.density (kg/m^3)",
                ))
            }
        }
        if !(self.angle.is_finite() && self.angle.abs() < 90.0) {
            return Err(Error::config(
                "projectile.angle",
                format!(
                    "must be between -90 and 90 degrees (exclusive), got {}",
                    num(self.angle)
                ),
            ));
        }
        // On fcc the top and bottom faces take an aim point [x, y] of the layer.
        let sides = matches!(self.edge, super::Edge::Left | super::Edge::Right);
        let fcc = kind == super::LatticeKind::Fcc;
        if self.z.is_some() && !fcc {
            return Err(Error::config(
                "projectile.z",
                "applies to the fcc lattice only (lattice.kind = \"fcc\"), on its left or right face",
            ));
        }
        for (key, v, wrong) in [
            ("projectile.x", self.x, sides),
            ("projectile.y", self.y, !sides && !fcc),
            ("projectile.z", self.z, !sides),
        ] {
            let Some(v) = v else { continue };
            if wrong {
                let give = match (sides, fcc) {
                    (true, true) => "y and projectile.z",
                    (true, false) => "y",
                    (false, true) => "x and projectile.y",
                    (false, false) => "x",
                };
                return Err(Error::config(
                    key,
                    format!(
                        "does not apply to a strike on the {} face; give projectile.{give}",
                        self.edge.name(),
                    ),
                ));
            }
            if !v.is_finite() {
                return Err(Error::config(
                    key,
                    format!("must be a finite position, got {}", num(v)),
                ));
            }
        }
        Ok(())
    }
}
