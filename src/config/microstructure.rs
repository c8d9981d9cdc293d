//! The `microstructure.*` section of a run config and its range checks. They live with the
//! config, not in the microstructure stage, so that the config depends on nothing above it.

use serde::{Deserialize, Serialize};

use crate::error::{num, Error, Result};

/// Fewest Potts states allowed (fewer states coalesce grains artificially).
pub const MIN_Q: u32 = 48;
/// Most Potts states allowed.
pub const MAX_Q: u32 = 1 << 16;
/// Most phases a config may list (so that all classes fit a `u8` index).
pub const MAX_PHASES: usize = 16;
/// Longest phase name.
pub const MAX_NAME: usize = 40;

/// `microstructure.microcracks.*`: give `fraction` or `count`, not both.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MicrocrackConfig {
    /// Fraction of all bonds broken before the run, in [0, 1).
    pub fraction: Option<f64>,
    /// Exact number of bonds broken before the run.
    pub count: Option<usize>,
}

/// `microstructure.grains.*`: give `radius` (Potts grain growth) or `map` (a file), not both.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GrainsConfig {
    /// Target mean grain radius `sqrt(mean area / pi)`, in units of r0.
    pub radius: Option<f64>,
    /// A grain map to use instead of growing one: `.png` (one colour per grain) or `.csv`
    /// (ny rows of nx integer ids, row 0 = impacted surface).
    pub map: Option<String>,
    /// Break energy of a grain-boundary bond over that of the matrix, in (0, 1].
    pub gb_energy_ratio: f64,
    /// Number of Potts states (>= 48); null = 64.
    pub q: Option<u32>,
    /// How grains of `radius` are made: `"potts"` (the source's normal grain growth, the
    /// default) or `"voronoi"` (the cells of random seeds, one per mean grain volume: for
    /// radii zero-temperature Potts growth does not reach, as on the fcc lattice).
    #[serde(skip_serializing_if = "GrainMethod::is_potts")]
    pub method: GrainMethod,
}

/// `microstructure.grains.method`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GrainMethod {
    /// Q-state Potts normal grain growth at zero temperature (MODEL.md section 5).
    #[default]
    Potts,
    /// The Voronoi cells of seeds at random sites.
    Voronoi,
}

impl GrainMethod {
    /// Whether it is the default, Potts growth.
    pub fn is_potts(&self) -> bool {
        *self == GrainMethod::Potts
    }
}

impl Default for GrainsConfig {
    fn default() -> Self {
        GrainsConfig {
            radius: None,
            map: None,
            gb_energy_ratio: 1.0,
            q: None,
            method: GrainMethod::Potts,
        }
    }
}

impl GrainsConfig {
    /// Whether the sample has grains.
    pub fn enabled(&self) -> bool {
        self.radius.is_some() || self.map.is_some()
    }
}

/// One entry of `microstructure.phases`: grains of this phase get its bond parameters
/// (each defaults to the material's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseConfig {
    /// Name, used for the phase's bond class and in `interfaces`.
    pub name: String,
    /// Area fraction of the sample given to this phase, in (0, 1]; all sum to 1.
    pub fraction: f64,
    /// Potential depth A, J.
    #[serde(default)]
    pub a: Option<f64>,
    /// Break length, m.
    #[serde(default)]
    pub rc: Option<f64>,
    /// Rest length, m (a misfit when it differs from the lattice spacing).
    #[serde(default)]
    pub r0: Option<f64>,
}

/// One entry of `microstructure.interfaces`: the boundary between grains of two phases
/// (or two grains of one phase).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceConfig {
    /// The two phase names (equal for the grain boundaries inside one phase).
    pub phases: [String; 2],
    /// Break energy over the weaker phase's, in (0, 1]; give this or `rc`.
    #[serde(default)]
    pub energy_ratio: Option<f64>,
    /// Explicit break length, m.
    #[serde(default)]
    pub rc: Option<f64>,
    /// Potential depth A, J; default the mean of the two phases'.
    #[serde(default)]
    pub a: Option<f64>,
    /// Rest length, m; default the mean of the two phases'.
    #[serde(default)]
    pub r0: Option<f64>,
}

/// `microstructure.*`
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MicrostructureConfig {
    /// Pre-broken bonds.
    pub microcracks: MicrocrackConfig,
    /// Grains: grown or read from a map.
    pub grains: GrainsConfig,
    /// Phases given to the grains; empty = one phase, the material.
    pub phases: Vec<PhaseConfig>,
    /// Interface properties per pair of phases; unlisted pairs use `grains.gb_energy_ratio`.
    pub interfaces: Vec<InterfaceConfig>,
}

impl MicrostructureConfig {
    /// Range checks of the microcrack, grain and phase settings that do not need the
    /// lattice.
    pub fn validate(&self) -> Result<()> {
        self.validate_microcracks()?;
        self.validate_grains()?;
        self.validate_phases()?;
        self.validate_interfaces()
    }

    /// Checks `microstructure.microcracks`.
    fn validate_microcracks(&self) -> Result<()> {
        let m = &self.microcracks;
        if m.fraction.is_some() && m.count.is_some() {
            return Err(Error::config(
                "microstructure.microcracks",
                "give fraction or count, not both",
            ));
        }
        if let Some(p) = m.fraction {
            if !(p.is_finite() && (0.0..1.0).contains(&p)) {
                return Err(Error::config(
                    "microstructure.microcracks.fraction",
                    format!("must be in [0, 1), got {}", num(p)),
                ));
            }
        }
        Ok(())
    }

    /// Checks `microstructure.grains`, and that phases come with grains.
    fn validate_grains(&self) -> Result<()> {
        let g = &self.grains;
        if g.radius.is_some() && g.map.is_some() {
            return Err(Error::config(
                "microstructure.grains",
                "give radius (grow grains) or map (read them), not both",
            ));
        }
        if let Some(r) = g.radius {
            if !(r.is_finite() && r >= 1.0) {
                return Err(Error::config(
                    "microstructure.grains.radius",
                    format!(
                        "must be a mean grain radius >= 1 (units of r0), got {}",
                        num(r)
                    ),
                ));
            }
        }
        let ratio = g.gb_energy_ratio;
        if !(ratio.is_finite() && ratio > 0.0 && ratio <= 1.0) {
            return Err(Error::config(
                "microstructure.grains.gb_energy_ratio",
                format!("must be in (0, 1], got {}", num(ratio)),
            ));
        }
        if g.method == GrainMethod::Voronoi {
            if g.radius.is_none() {
                return Err(Error::config(
                    "microstructure.grains.method",
                    "\"voronoi\" makes grains of microstructure.grains.radius: give a radius (a map's grains are its own)",
                ));
            }
            if g.q.is_some() {
                return Err(Error::config(
                    "microstructure.grains.q",
                    "is the number of Potts states; microstructure.grains.method \"voronoi\" takes none",
                ));
            }
        }
        if let Some(q) = g.q {
            if !(MIN_Q..=MAX_Q).contains(&q) {
                return Err(Error::config(
                    "microstructure.grains.q",
                    format!("must be between {MIN_Q} and {MAX_Q}, got {q}"),
                ));
            }
        }
        if !g.enabled() && (!self.phases.is_empty() || !self.interfaces.is_empty()) {
            return Err(Error::config(
                "microstructure.phases",
                "phases and interfaces are given to grains: set microstructure.grains.radius or microstructure.grains.map too",
            ));
        }
        Ok(())
    }

    /// Checks `microstructure.phases` on their own.
    fn validate_phases(&self) -> Result<()> {
        let phases = &self.phases;
        if phases.len() > MAX_PHASES {
            return Err(Error::config(
                "microstructure.phases",
                format!(
                    "at most {MAX_PHASES} phases are allowed, got {}",
                    phases.len()
                ),
            ));
        }
        for (k, p) in phases.iter().enumerate() {
            let key = |f: &str| format!("microstructure.phases[{k}].{f}");
            // Interface classes are named `gb:x` and `x/y`: with these characters a phase name
            // can never equal a class name made from others.
            let valid = !p.name.is_empty()
                && p.name.len() <= MAX_NAME
                && p.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !valid {
                return Err(Error::config(
                    key("name"),
                    format!(
                        "a phase name is 1 to {MAX_NAME} letters, digits, '_' or '-' (class names \"gb:NAME\" and \"A/B\" are made from them), got {:?}",
                        p.name
                    ),
                ));
            }
            if phases[..k].iter().any(|o| o.name == p.name) {
                return Err(Error::config(
                    key("name"),
                    format!("phase names must be distinct; {:?} is given twice", p.name),
                ));
            }
            if !(p.fraction.is_finite() && p.fraction > 0.0 && p.fraction <= 1.0) {
                return Err(Error::config(
                    key("fraction"),
                    format!("must be in (0, 1], got {}", num(p.fraction)),
                ));
            }
            positive(key("a"), p.a)?;
            positive(key("rc"), p.rc)?;
            positive(key("r0"), p.r0)?;
        }
        if !phases.is_empty() {
            let sum: f64 = phases.iter().map(|p| p.fraction).sum();
            if (sum - 1.0).abs() > 1e-6 {
                return Err(Error::config(
                    "microstructure.phases",
                    format!("the phase fractions must sum to 1, got {sum}"),
                ));
            }
        }
        Ok(())
    }

    /// Checks `microstructure.interfaces` against the phases.
    fn validate_interfaces(&self) -> Result<()> {
        let phases = &self.phases;
        let names: Vec<&str> = if phases.is_empty() {
            vec!["matrix"]
        } else {
            phases.iter().map(|p| p.name.as_str()).collect()
        };
        let mut seen = Vec::new();
        for (k, it) in self.interfaces.iter().enumerate() {
            let key = |f: &str| format!("microstructure.interfaces[{k}].{f}");
            let mut pair = [0usize; 2];
            for (s, n) in it.phases.iter().enumerate() {
                pair[s] = names.iter().position(|m| m == n).ok_or_else(|| {
                    Error::config(
                        key("phases"),
                        format!("unknown phase {n:?}; allowed: {}", names.join(", ")),
                    )
                })?;
            }
            pair.sort_unstable();
            if seen.contains(&pair) {
                return Err(Error::config(
                    key("phases"),
                    "this pair of phases is listed twice",
                ));
            }
            seen.push(pair);
            match (it.energy_ratio, it.rc) {
                (Some(_), Some(_)) => {
                    return Err(Error::config(
                        key("rc"),
                        "give energy_ratio or rc, not both",
                    ))
                }
                (Some(r), None) if !(r.is_finite() && r > 0.0 && r <= 1.0) => {
                    return Err(Error::config(
                        key("energy_ratio"),
                        format!("must be in (0, 1], got {}", num(r)),
                    ))
                }
                _ => {}
            }
            positive(key("rc"), it.rc)?;
            positive(key("a"), it.a)?;
            positive(key("r0"), it.r0)?;
        }
        Ok(())
    }
}

/// Error unless `v` is absent or a finite number > 0.
fn positive(key: String, v: Option<f64>) -> Result<()> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(Error::config(
            key,
            format!("must be a finite number > 0, got {}", num(x)),
        )),
        _ => Ok(()),
    }
}
