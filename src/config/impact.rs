//! `impact.*`: the pulse (MODEL.md section 4, profiles of section 8) and where it acts: a
//! patch of an edge on the triangle, a disc of a face on fcc (section 9: layer 0 by default).

use serde::{Deserialize, Serialize};

use super::{Edge, LatticeKind, ProfileConfig};
use crate::error::{num, Error, Result};

/// `impact.center`: where the loaded particles are centred.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number (a column or row along the loaded edge, on the triangle) or [x, y] (a point of the loaded face in r0, on fcc: [y, z] on the left or right face)"
)]
pub enum ImpactCenter {
    /// On the triangle: a position along the loaded edge (a column of the top or bottom
    /// row, a row of the left or right column).
    Along(f64),
    /// On fcc: a point of the loaded face, r0, in the frame of the sites (site 0 at the
    /// origin, as in the exports): `[x, y]` on layer 0 or the last, `[y, z]` on the left or
    /// right face.
    Point([f64; 2]),
}

/// `impact.*`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpactConfig {
    /// Peak force per loaded particle, N.
    pub f_max: f64,
    /// Loaded columns of row 0.
    pub width: usize,
    /// Centre of the loaded particles ([`ImpactCenter`]); null = the middle of the edge
    /// (of the loaded face on fcc).
    pub center: Option<ImpactCenter>,
    /// On the fcc lattice, the loaded disc's radius, r0 (default 5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Steps from 0 to the peak.
    pub rise_steps: u32,
    /// Steps from the peak back to 0.
    pub fall_steps: u32,
    /// The loaded edge; the force pushes into the sample, normal to it.
    pub edge: Edge,
    /// `"triangle"`, `"rectangle"` or a table (see [`ProfileConfig`]).
    pub profile: ProfileConfig,
}

impl Default for ImpactConfig {
    fn default() -> Self {
        ImpactConfig {
            f_max: 0.375,
            width: 10,
            center: None,
            radius: None,
            rise_steps: 250,
            fall_steps: 250,
            edge: Edge::Top,
            profile: ProfileConfig::default(),
        }
    }
}

impl ImpactConfig {
    /// The centre along the loaded edge (the triangle's form; `None` on fcc's).
    pub fn center_along(&self) -> Option<f64> {
        match self.center {
            Some(ImpactCenter::Along(c)) => Some(c),
            _ => None,
        }
    }

    /// The centre of the disc in layer 0, r0 (fcc's form; `None` on the triangle's).
    pub fn center_point(&self) -> Option<[f64; 2]> {
        match self.center {
            Some(ImpactCenter::Point(p)) => Some(p),
            _ => None,
        }
    }

    /// Checks the keys that depend on the lattice `kind`: `radius` and the form of
    /// `center`.
    pub fn validate(&self, kind: LatticeKind) -> Result<()> {
        let fcc = kind == LatticeKind::Fcc;
        match (self.center, fcc) {
            (Some(ImpactCenter::Point(p)), false) => {
                return Err(Error::config(
                    "impact.center",
                    format!(
                        "is a position along the loaded edge on the triangular lattice (a number), got [{}, {}]",
                        num(p[0]),
                        num(p[1])
                    ),
                ))
            }
            (Some(ImpactCenter::Along(c)), true) => {
                return Err(Error::config(
                    "impact.center",
                    format!(
                        "is a point of the loaded face in r0 on the fcc lattice ([x, y] on top or bottom, [y, z] on left or right), got the number {}",
                        num(c)
                    ),
                ))
            }
            (Some(ImpactCenter::Point(p)), true) if !p.iter().all(|x| x.is_finite()) => {
                return Err(Error::config(
                    "impact.center",
                    "must be a point [x, y] of finite numbers (r0)",
                ))
            }
            _ => {}
        }
        if let Some(r) = self.radius {
            if !fcc {
                return Err(Error::config(
                    "impact.radius",
                    "applies to the fcc lattice only (lattice.kind = \"fcc\"); on the triangle give impact.width",
                ));
            }
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::config(
                    "impact.radius",
                    format!("must be a finite radius > 0 (r0), got {}", num(r)),
                ));
            }
        }
        Ok(())
    }
}
