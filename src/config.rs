//! Run configuration: JSON with defaults for every key, `--set key=value` overrides, and
//! validation whose errors name the dotted key and the allowed range.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::{num, Error, Result};
use crate::model::MaterialSpec;

pub mod geometry;
pub mod impact;
pub mod lattice;
pub mod loads;
pub mod microstructure;
pub mod overrides;

pub use self::impact::{ImpactCenter, ImpactConfig};
pub use self::lattice::{LatticeConfig, LatticeKind};
pub use self::loads::{Axis, ProjectileConfig, StageConfig, TensionConfig};
pub use self::overrides::{apply_override, check_keys_once, set_path};

pub use self::geometry::{
    BoundariesConfig, Boundary, Crack, Edge, GeometryConfig, Hole, ProfileConfig,
};

pub use self::microstructure::{
    GrainsConfig, InterfaceConfig, MicrocrackConfig, MicrostructureConfig, PhaseConfig,
};

/// Working precision of an engine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Single precision (the GPU engine's).
    #[default]
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// `"f32"` or `"f64"`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// `run.*`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSettings {
    /// Number of time steps.
    pub steps: u32,
    /// Time step, s.
    pub dt: f64,
    /// Steps between observations (counts, energies).
    pub observe_every: u32,
    /// Whether bonds break; false gives a purely elastic run.
    pub breaking: bool,
    /// Viscous damping rate, 1/s, on the velocity relative to the affine field of a
    /// tension test (to rest otherwise); 0 = none.
    pub damping: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            steps: 5000,
            dt: 1e-10,
            observe_every: 10,
            breaking: true,
            damping: 0.0,
        }
    }
}

/// A whole run. Every key has a default: `RunConfig::default()` is the reference case of
/// MODEL.md (100 x 101 Al2O3, F_max 0.375 N, 5000 steps of 0.1 ns).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Lattice size.
    pub lattice: LatticeConfig,
    /// Material preset or constants.
    pub material: MaterialSpec,
    /// Impact load.
    pub impact: ImpactConfig,
    /// Time integration and observation.
    pub run: RunSettings,
    /// Engine precision.
    pub precision: Precision,
    /// Seed of every random choice (microcracks, grains); written as a string.
    #[serde(with = "crate::json::seed")]
    pub seed: u64,
    /// Pre-broken bonds and grains.
    pub microstructure: MicrostructureConfig,
    /// The sample's shape: mask, holes, cracks.
    pub geometry: GeometryConfig,
    /// What holds each edge.
    pub boundaries: BoundariesConfig,
    /// A tension test; null = none. With it, there is no pulse unless `impact` is given.
    pub tension: Option<TensionConfig>,
    /// A rigid disc striking the top face; null = none. With it, there is no pulse unless
    /// `impact` is given.
    pub projectile: Option<ProjectileConfig>,
    /// Loads one after another on the same sample (each with its own steps); empty = one
    /// stage of `run.steps` with the top-level loads.
    pub stages: Vec<StageConfig>,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            lattice: LatticeConfig::default(),
            material: MaterialSpec::default(),
            impact: ImpactConfig::default(),
            run: RunSettings::default(),
            precision: Precision::F32,
            seed: 1,
            microstructure: MicrostructureConfig::default(),
            geometry: GeometryConfig::default(),
            boundaries: BoundariesConfig::default(),
            tension: None,
            projectile: None,
            stages: Vec::new(),
        }
    }
}

impl RunConfig {
    /// Every projectile of the run with its key (`projectile` or `stages.K.projectile`)
    /// and the tension test beside it in its stage.
    pub fn projectiles(&self) -> Vec<(String, &ProjectileConfig, Option<&TensionConfig>)> {
        let top = self
            .projectile
            .iter()
            .map(|p| ("projectile".to_string(), p, self.tension.as_ref()));
        let staged = self.stages.iter().enumerate().filter_map(|(k, s)| {
            s.projectile
                .as_ref()
                .map(|p| (format!("stages.{k}.projectile"), p, s.tension.as_ref()))
        });
        top.chain(staged).collect()
    }

    /// Parses a config from JSON text and applies `key=value` overrides.
    pub fn from_json_with_overrides(text: Option<&str>, overrides: &[String]) -> Result<Self> {
        let mut value = match text {
            Some(t) => crate::json::parse_strict(t, "--config")?,
            None => Value::Object(Default::default()),
        };
        if !value.is_object() {
            return Err(Error::config("<config file>", "must be a JSON object"));
        }
        for o in overrides {
            apply_override(&mut value, o)?;
        }
        Self::from_value(value)
    }

    /// Deserialises a JSON value; errors name the dotted key. A config with `tension` and
    /// no `impact` has no pulse (`impact.f_max` 0).
    pub fn from_value(value: Value) -> Result<Self> {
        let given = |k: &str| value.get(k).is_some_and(|t| !t.is_null());
        let no_pulse = (given("tension") || given("projectile")) && value.get("impact").is_none();
        let given_steps = value.pointer("/run/steps").is_some();
        let impact_given = value.get("impact").is_some();
        let mut cfg: RunConfig = serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            Error::config(
                if path == "." {
                    "<config>".to_string()
                } else {
                    path
                },
                e.into_inner().to_string(),
            )
        })?;
        if no_pulse {
            cfg.impact.f_max = 0.0;
        }
        if !cfg.stages.is_empty() {
            cfg.resolve_stages(given_steps, impact_given)?;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Beside `stages`, the top-level loads are off and `run.steps` is their total: a
    /// pulse, a tension test or damping given at the top level (or a different
    /// `run.steps`) is refused, naming the key.
    fn resolve_stages(&mut self, steps_given: bool, impact_given: bool) -> Result<()> {
        if self.stages.len() > loads::MAX_STAGES {
            return Err(Error::config(
                "stages",
                format!(
                    "may list at most {} stages, got {}",
                    loads::MAX_STAGES,
                    self.stages.len()
                ),
            ));
        }
        let total: u64 = self.stages.iter().map(|s| s.steps as u64).sum();
        let inside = "beside stages; give it inside a stage (stages.K.impact, .tension, .projectile, .damping)";
        let table = matches!(self.impact.profile, ProfileConfig::Points(_))
            || self
                .input_files()
                .iter()
                .any(|(k, _)| *k == "impact.profile");
        if impact_given && (self.impact.f_max != 0.0 || table) {
            return Err(Error::config("impact", format!("is refused {inside}")));
        }
        // The top-level pulse is off beside stages.
        self.impact.f_max = 0.0;
        if self.tension.is_some() {
            return Err(Error::config("tension", format!("is refused {inside}")));
        }
        if self.projectile.is_some() {
            return Err(Error::config("projectile", format!("is refused {inside}")));
        }
        if self.run.damping != 0.0 {
            return Err(Error::config("run.damping", format!("is refused {inside}")));
        }
        if steps_given && self.run.steps as u64 != total {
            return Err(Error::config(
                "run.steps",
                format!("is refused beside stages (they last {total} steps in all); leave it out"),
            ));
        }
        if total > 100_000_000 {
            return Err(Error::config(
                "stages",
                format!("last {total} steps in all; at most 100000000"),
            ));
        }
        self.run.steps = total as u32;
        for (k, s) in self.stages.iter().enumerate() {
            s.validate(k, self.run.dt, self.lattice.kind)?;
        }
        Ok(())
    }

    /// Range checks that do not need the lattice built (those that do live in
    /// [`crate::sample::Sample::build`]).
    pub fn validate(&self) -> Result<()> {
        let r = &self.run;
        if !(1..=100_000_000).contains(&r.steps) {
            return Err(Error::config(
                "run.steps",
                format!("must be between 1 and 100000000, got {}", r.steps),
            ));
        }
        if !(r.dt.is_finite() && r.dt > 0.0) {
            return Err(Error::config(
                "run.dt",
                format!("must be a finite time step > 0 s, got {}", num(r.dt)),
            ));
        }
        if r.observe_every == 0 || r.observe_every > r.steps {
            return Err(Error::config(
                "run.observe_every",
                format!(
                    "must be between 1 and run.steps = {}, got {}",
                    r.steps, r.observe_every
                ),
            ));
        }
        let g = r.damping;
        if !(g.is_finite() && g >= 0.0 && g * r.dt < 1.0) {
            return Err(Error::config(
                "run.damping",
                format!(
                    "must be >= 0 1/s with run.damping * run.dt < 1, got {}",
                    num(g)
                ),
            ));
        }
        if let Some(t) = &self.tension {
            t.validate()?;
        }
        if let Some(p) = &self.projectile {
            p.validate(self.lattice.kind)?;
        }
        self.lattice.validate()?;
        self.impact.validate(self.lattice.kind)?;
        self.geometry.validate(self.lattice.kind)?;
        self.boundaries.validate(self.lattice.nx)?;
        self.microstructure.validate()
    }

    /// The files the run reads, with the key that names each: a grain map, a mask, a
    /// pulse table. A study hashes them into its identity.
    pub fn input_files(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        if let Some(p) = &self.microstructure.grains.map {
            out.push(("microstructure.grains.map", p.clone()));
        }
        if let Some(p) = &self.geometry.mask {
            out.push(("geometry.mask", p.clone()));
        }
        if let ProfileConfig::Named(p) = &self.impact.profile {
            if p.to_ascii_lowercase().ends_with(".csv") {
                out.push(("impact.profile", p.clone()));
            }
        }
        out
    }

    /// The config as JSON with every default filled in.
    pub fn to_value(&self) -> Value {
        serde_json::to_value(self).expect("config serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reference_case() {
        let c = RunConfig::from_json_with_overrides(None, &[]).unwrap();
        assert_eq!((c.lattice.nx, c.lattice.ny, c.run.steps), (100, 101, 5000));
        assert_eq!(c.impact.f_max, 0.375);
    }

    #[test]
    fn overrides_set_nested_keys_and_strings() {
        let c = RunConfig::from_json_with_overrides(
            Some(r#"{"lattice": {"nx": 40}}"#),
            &[
                "impact.f_max=0.75".into(),
                "precision=f64".into(),
                "material.rc=1.001e-5".into(),
            ],
        )
        .unwrap();
        assert_eq!(c.lattice.nx, 40);
        assert_eq!(c.lattice.ny, 101);
        assert_eq!(c.impact.f_max, 0.75);
        assert_eq!(c.precision, Precision::F64);
        assert_eq!(c.material.resolve().unwrap().rc, 1.001e-5);
    }

    #[test]
    fn errors_name_the_key() {
        // An unknown key (`lattice.nz` is known: the fcc lattice's layers).
        let e = RunConfig::from_json_with_overrides(None, &["lattice.nw=3".into()]).unwrap_err();
        assert!(
            e.to_string().contains("lattice") && e.to_string().contains("nw"),
            "{e}"
        );
        let e =
            RunConfig::from_json_with_overrides(None, &["impact.f_max=abc".into()]).unwrap_err();
        assert!(e.to_string().contains("impact.f_max"), "{e}");
        let e =
            RunConfig::from_json_with_overrides(None, &["run.observe_every=0".into()]).unwrap_err();
        assert!(e.to_string().contains("run.observe_every"), "{e}");
        // Messages that say what is wrong with the value, not with its type.
        for (set, key, says) in [
            (
                "impact.f_max=1e309",
                "impact.f_max",
                "past the largest number",
            ),
            ("seed=1.5", "seed", "not a whole number"),
            ("seed=1e20", "seed", "write it as a string"),
            (
                "stages.2.tension.strain_rate=1e5",
                "stages",
                "give the whole list first",
            ),
        ] {
            let e = RunConfig::from_json_with_overrides(None, &[set.into()]).unwrap_err();
            let text = e.to_string();
            assert!(text.contains(key) && text.contains(says), "{set}: {text}");
        }
        for (set, key) in [
            (
                "microstructure.grains.gb_energy_ratio=0",
                "microstructure.grains.gb_energy_ratio",
            ),
            (
                "microstructure.grains.gb_energy_ratio=1.5",
                "microstructure.grains.gb_energy_ratio",
            ),
            (
                "microstructure.grains.radius=0.5",
                "microstructure.grains.radius",
            ),
            ("microstructure.grains.q=10", "microstructure.grains.q"),
            ("microstructure.grains.colour=1", "microstructure.grains"),
        ] {
            let e = RunConfig::from_json_with_overrides(None, &[set.into()])
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(key) && e.contains("invalid setting"),
                "{set}: {e}"
            );
        }
    }
}
