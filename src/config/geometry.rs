//! The `geometry.*` and `boundaries.*` sections of a run config (MODEL.md section 8) and
//! their range checks: the sample's shape (mask picture, holes, straight cracks) and what
//! holds each edge.

use serde::{Deserialize, Serialize};

use crate::config::LatticeKind;
use crate::error::{num, Error, Result};

/// Most holes or cracks a config may list.
pub const MAX_FEATURES: usize = 10_000;

/// `geometry.*`: the lattice cut by a shape. Coordinates are in r0, x along the rows from
/// the left edge's sites, y into the sample from row 0 (the impacted face).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometryConfig {
    /// A picture (PNG) scaled to the lattice: particles where it is dark; its first pixel
    /// row is row 0.
    pub mask: Option<String>,
    /// Circular holes: sites strictly inside are removed. On the fcc lattice a hole is a
    /// cylinder through every layer, or with `z` a spherical pore.
    pub holes: Vec<Hole>,
    /// Straight cracks: every bond that properly crosses a segment starts broken.
    pub cracks: Vec<Crack>,
}

/// One entry of `geometry.holes`, in r0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hole {
    /// Centre, x.
    pub x: f64,
    /// Centre, y (depth from row 0).
    pub y: f64,
    /// Radius, > 0.
    pub radius: f64,
    /// Centre, depth below layer 0 (fcc only): the hole is then a sphere (a pore), not a
    /// cylinder through the layers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
}

/// One entry of `geometry.cracks`: the segment from `(x0, y0)` to `(x1, y1)`, in r0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crack {
    /// Start, x.
    pub x0: f64,
    /// Start, y.
    pub y0: f64,
    /// End, x.
    pub x1: f64,
    /// End, y.
    pub y1: f64,
}

impl GeometryConfig {
    /// Whether the sample is the whole lattice with no crack (the source's).
    pub fn is_plain(&self) -> bool {
        self.mask.is_none() && self.holes.is_empty() && self.cracks.is_empty()
    }

    /// Whether sites are removed (mask or holes).
    pub fn cuts_sites(&self) -> bool {
        self.mask.is_some() || !self.holes.is_empty()
    }

    /// Range checks that need no lattice, on a lattice of `kind`.
    pub fn validate(&self, kind: LatticeKind) -> Result<()> {
        for (key, n) in [
            ("geometry.holes", self.holes.len()),
            ("geometry.cracks", self.cracks.len()),
        ] {
            if n > MAX_FEATURES {
                return Err(Error::config(
                    key,
                    format!("may list at most {MAX_FEATURES} entries, got {n}"),
                ));
            }
        }
        let finite = |key: String, v: f64| {
            if v.is_finite() && v.abs() <= 1e7 {
                Ok(())
            } else {
                Err(Error::config(
                    key,
                    format!("must be a finite number of r0 within +-1e7, got {}", num(v)),
                ))
            }
        };
        for (i, h) in self.holes.iter().enumerate() {
            finite(format!("geometry.holes.{i}.x"), h.x)?;
            finite(format!("geometry.holes.{i}.y"), h.y)?;
            if let Some(z) = h.z {
                if kind == LatticeKind::Triangle {
                    return Err(Error::config(
                        format!("geometry.holes.{i}.z"),
                        "is the depth of a spherical pore on an fcc lattice (lattice.kind = \"fcc\"); a triangular lattice's holes are circles {x, y, radius}",
                    ));
                }
                finite(format!("geometry.holes.{i}.z"), z)?;
            }
            if !(h.radius.is_finite() && h.radius > 0.0 && h.radius <= 1e7) {
                return Err(Error::config(
                    format!("geometry.holes.{i}.radius"),
                    format!("must be > 0 and at most 1e7 r0, got {}", num(h.radius)),
                ));
            }
        }
        for (i, c) in self.cracks.iter().enumerate() {
            for (k, v) in [("x0", c.x0), ("y0", c.y0), ("x1", c.x1), ("y1", c.y1)] {
                finite(format!("geometry.cracks.{i}.{k}"), v)?;
            }
            if c.x0 == c.x1 && c.y0 == c.y1 {
                return Err(Error::config(
                    format!("geometry.cracks.{i}"),
                    "is a single point (x0, y0) = (x1, y1); a crack needs two distinct ends",
                ));
            }
        }
        Ok(())
    }
}

/// What holds one edge of the sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// A free surface (the source's).
    #[default]
    Free,
    /// Displacement held at 0.
    Fixed,
    /// Bonds wrap across to the opposite edge (left with right only).
    Periodic,
}

/// `boundaries.*`: one [`Boundary`] per edge of the lattice (its outermost rows and
/// columns).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoundariesConfig {
    /// Row 0, the impacted face.
    pub top: Boundary,
    /// The last row.
    pub bottom: Boundary,
    /// Column 0.
    pub left: Boundary,
    /// The last column.
    pub right: Boundary,
}

impl BoundariesConfig {
    /// The boundary of `edge` (on fcc: top layer 0, bottom the last, left and right the
    /// rows' ends).
    pub fn of(&self, edge: super::Edge) -> Boundary {
        match edge {
            super::Edge::Top => self.top,
            super::Edge::Bottom => self.bottom,
            super::Edge::Left => self.left,
            super::Edge::Right => self.right,
        }
    }

    /// Whether the lattice wraps in x.
    pub fn periodic_x(&self) -> bool {
        self.left == Boundary::Periodic
    }

    /// Whether any edge is fixed.
    pub fn any_fixed(&self) -> bool {
        [self.top, self.bottom, self.left, self.right].contains(&Boundary::Fixed)
    }

    /// Range checks: periodic only for left and right, and both together; a periodic
    /// strip needs `nx >= 3` (else a wrap bond would double a bond).
    pub fn validate(&self, nx: usize) -> Result<()> {
        for (key, b) in [
            ("boundaries.top", self.top),
            ("boundaries.bottom", self.bottom),
        ] {
            if b == Boundary::Periodic {
                return Err(Error::config(
                    key,
                    "must be \"free\" or \"fixed\"; only left and right can be periodic (together)",
                ));
            }
        }
        if (self.left == Boundary::Periodic) != (self.right == Boundary::Periodic) {
            return Err(Error::config(
                "boundaries.left",
                format!(
                    "and boundaries.right must be periodic together, got \"{}\" and \"{}\"",
                    name(self.left),
                    name(self.right)
                ),
            ));
        }
        if self.periodic_x() && nx < 3 {
            return Err(Error::config(
                "lattice.nx",
                format!("must be at least 3 with periodic left and right boundaries, got {nx}"),
            ));
        }
        Ok(())
    }
}

fn name(b: Boundary) -> &'static str {
    match b {
        Boundary::Free => "free",
        Boundary::Fixed => "fixed",
        Boundary::Periodic => "periodic",
    }
}

/// An edge of the sample, for loads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Edge {
    /// Row 0 (the source's impacted face); the load pushes in +y.
    #[default]
    Top,
    /// The last row; the load pushes in -y.
    Bottom,
    /// Column 0; the load pushes in +x.
    Left,
    /// The last column; the load pushes in -x.
    Right,
}

impl Edge {
    /// Its name in configs.
    pub fn name(self) -> &'static str {
        match self {
            Edge::Top => "top",
            Edge::Bottom => "bottom",
            Edge::Left => "left",
            Edge::Right => "right",
        }
    }

    /// Whether it is the top face (the default; left out of written configs where it was
    /// added later, so older ones read and hash the same).
    pub fn is_top(&self) -> bool {
        *self == Edge::Top
    }
}

/// `impact.profile`: the pulse's shape in time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ProfileConfig {
    /// `"triangle"`, `"rectangle"`, or the path of a CSV table (time in ns, force per
    /// particle in N).
    Named(String),
    /// The table inline: `[[time_ns, force_n], ...]`.
    Points(Vec<[f64; 2]>),
}

impl Default for ProfileConfig {
    fn default() -> Self {
        ProfileConfig::Named("triangle".into())
    }
}
