//! Materials: the Al2O3 preset of MODEL.md Table 1 and materials derived from
//! (density, bulk modulus, surface energy, spacing).

use serde::{Deserialize, Serialize};

use crate::error::{num, Error, Result};

/// Resolved material constants (SI units). `A = C`, `B = 2A` in the bond potential.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name for outputs (`"al2o3"` or `"custom"`).
    pub name: String,
    /// Mass density, kg/m^3 (documentation; the particle mass is `mass`).
    pub density: f64,
    /// 3D bulk modulus, Pa.
    pub bulk_modulus: f64,
    /// Surface energy gamma, J/m^2.
    pub surface_energy: f64,
    /// Lattice spacing and bond rest length r0, m.
    pub r0: f64,
    /// Potential depth A of `Phi(r) = A (1 - (r0/r)^6)^2`, J.
    pub a: f64,
    /// Break length rc, m.
    pub rc: f64,
    /// Particle mass, kg.
    pub mass: f64,
}

/// `A = K r0^3 / (36 sqrt 3)`: the triangular lattice's 2D bulk modulus `sqrt(3) k / 2`
/// with `k = 72 A / r0^2`, divided by the thickness `r0` (MODEL.md section 3).
pub fn potential_depth(bulk_modulus: f64, r0: f64) -> f64 {
    bulk_modulus * r0.powi(3) / (36.0 * 3f64.sqrt())
}

/// Break length from the Griffith condition `Phi(rc) = 2 gamma r0 r0`.
/// `None` when the surface energy exceeds what the potential can hold (`Phi(inf) = A`).
pub fn griffith_break_length(a: f64, r0: f64, surface_energy: f64) -> Option<f64> {
    break_length_for_energy(a, r0, 2.0 * surface_energy * r0 * r0)
}

/// The length `r > r0` at which `Phi(r) = energy`: `r0 (1 - sqrt(energy / A))^(-1/6)`.
pub fn break_length_for_energy(a: f64, r0: f64, energy: f64) -> Option<f64> {
    let x = (energy / a).sqrt();
    (energy > 0.0 && x < 1.0).then(|| r0 * (1.0 - x).powf(-1.0 / 6.0))
}

/// Mass of a particle that stands for `density * (sqrt 3 / 2) r0^2 * r0` of material.
pub fn particle_mass(density: f64, r0: f64) -> f64 {
    density * 3f64.sqrt() / 2.0 * r0.powi(3)
}

impl Material {
    /// The Al2O3 preset: MODEL.md Table 1 exactly as the source lists it (its mass is 1.5%
    /// below the density's value, and rc is rounded to 1.002 r0).
    pub fn al2o3() -> Self {
        let r0 = 1.0e-5;
        Material {
            name: "al2o3".into(),
            density: 3.8e3,
            bulk_modulus: 350e9,
            surface_energy: 4.0,
            r0,
            a: 5.613127e-6,
            rc: 1.002 * r0,
            mass: 3.2418e-12,
        }
    }

    /// A material derived from its four physical constants (MODEL.md section 3).
    pub fn derived(density: f64, bulk_modulus: f64, surface_energy: f64, r0: f64) -> Result<Self> {
        let check = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::config(
                    key,
                    format!("must be a finite number > 0, got {}", num(v)),
                ))
            }
        };
        check("material.density", density)?;
        check("material.bulk_modulus", bulk_modulus)?;
        check("material.surface_energy", surface_energy)?;
        check("material.r0", r0)?;
        let a = potential_depth(bulk_modulus, r0);
        let mass = particle_mass(density, r0);
        for (what, v, unit) in [("potential depth A", a, "J"), ("particle mass", mass, "kg")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(
                    "material",
                    format!(
                        "density = {} kg/m^3, bulk_modulus = {} Pa and r0 = {} m give a {what} of {} {unit}, which is not a finite number > 0; use SI values of a real material (r0 is about 1e-5 m)",
                        num(density), num(bulk_modulus), num(r0), num(v)
                    ),
                ));
            }
        }
        let rc = griffith_break_length(a, r0, surface_energy).ok_or_else(|| {
            Error::config(
                "material.surface_energy",
                format!(
                    "2 gamma r0^2 must be below the potential depth A = {a:.4e} J, i.e. gamma < {:.4e} J/m^2",
                    a / (2.0 * r0 * r0)
                ),
            )
        })?;
        Ok(Material {
            name: "custom".into(),
            density,
            bulk_modulus,
            surface_energy,
            r0,
            a,
            rc,
            mass,
        })
    }

    /// Bond stiffness at rest, `k = Phi''(r0) = 72 A / r0^2`, N/m.
    pub fn stiffness(&self) -> f64 {
        72.0 * self.a / (self.r0 * self.r0)
    }

    /// Energy a matrix bond holds when it breaks, `Phi(rc)`, J.
    pub fn break_energy(&self) -> f64 {
        crate::model::bond_law::potential(self.a, self.r0, self.rc)
    }

    /// Longitudinal wave speed of the lattice, `r0 sqrt(9k / 8m)`, m/s.
    pub fn longitudinal_wave_speed(&self) -> f64 {
        self.r0 * (9.0 * self.stiffness() / (8.0 * self.mass)).sqrt()
    }

    /// Shear wave speed of the lattice, `r0 sqrt(3k / 8m)`, m/s.
    pub fn shear_wave_speed(&self) -> f64 {
        self.r0 * (3.0 * self.stiffness() / (8.0 * self.mass)).sqrt()
    }

    /// 2D bulk modulus of the nearest-neighbour triangular lattice, `sqrt(3) k / 2`, N/m.
    pub fn bulk_modulus_2d(&self) -> f64 {
        3f64.sqrt() * self.stiffness() / 2.0
    }

    /// Checks the constants an engine relies on.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("material.r0", self.r0),
            ("material.a", self.a),
            ("material.mass", self.mass),
            ("material.rc", self.rc),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(
                    key,
                    format!("must be a finite number > 0, got {}", num(v)),
                ));
            }
        }
        if self.rc <= self.r0 {
            return Err(Error::config(
                "material.rc",
                format!("must be above r0 = {:e} m, got {:e} m", self.r0, self.rc),
            ));
        }
        Ok(())
    }
}

/// How a config names a material: a preset (`"al2o3"`), or an object with either a preset
/// and overrides or the four physical constants (and optional overrides of `a`, `rc`, `mass`).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum MaterialSpec {
    /// A preset by name.
    Preset(String),
    /// Constants, each optional where a preset supplies it.
    Custom(CustomMaterial),
}

/// Fields of a material given as an object in the config.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomMaterial {
    /// Start from this preset.
    pub preset: Option<String>,
    /// kg/m^3
    pub density: Option<f64>,
    /// Pa
    pub bulk_modulus: Option<f64>,
    /// J/m^2
    pub surface_energy: Option<f64>,
    /// m
    pub r0: Option<f64>,
    /// Override of the potential depth A, J.
    pub a: Option<f64>,
    /// Override of the break length, m.
    pub rc: Option<f64>,
    /// Override of the particle mass, kg.
    pub mass: Option<f64>,
}

impl<'de> Deserialize<'de> for MaterialSpec {
    // By hand rather than `untagged`, so that a bad field is named instead of
    // "did not match any variant".
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::String(s) => Ok(MaterialSpec::Preset(s)),
            v @ serde_json::Value::Object(_) => serde_json::from_value(v).map(MaterialSpec::Custom).map_err(D::Error::custom),
            other => Err(D::Error::custom(format!(
                "expected a preset name such as \"al2o3\" or an object of material constants, got {other}"
            ))),
        }
    }
}

impl Default for MaterialSpec {
    fn default() -> Self {
        MaterialSpec::Preset("al2o3".into())
    }
}

fn preset(name: &str) -> Result<Material> {
    match name {
        "al2o3" => Ok(Material::al2o3()),
        other => Err(Error::config(
            "material",
            format!("unknown preset {other:?}; allowed: \"al2o3\", or an object with density, bulk_modulus, surface_energy and r0"),
        )),
    }
}

impl MaterialSpec {
    /// Resolves the spec into constants and checks them.
    pub fn resolve(&self) -> Result<Material> {
        let m = match self {
            MaterialSpec::Preset(name) => preset(name)?,
            MaterialSpec::Custom(c) => {
                let mut m = match &c.preset {
                    Some(p) => {
                        if c.density.is_some()
                            || c.bulk_modulus.is_some()
                            || c.surface_energy.is_some()
                            || c.r0.is_some()
                        {
                            return Err(Error::config(
                                "material",
                                "a preset fixes density, bulk_modulus, surface_energy and r0; only a, rc and mass may be overridden",
                            ));
                        }
                        preset(p)?
                    }
                    None => {
                        let need = |key: &'static str, v: Option<f64>| {
                            v.ok_or_else(|| {
                                Error::config(key, "is required when no preset is named")
                            })
                        };
                        Material::derived(
                            need("material.density", c.density)?,
                            need("material.bulk_modulus", c.bulk_modulus)?,
                            need("material.surface_energy", c.surface_energy)?,
                            need("material.r0", c.r0)?,
                        )?
                    }
                };
                if let Some(a) = c.a {
                    m.a = a;
                }
                if let Some(rc) = c.rc {
                    m.rc = rc;
                }
                if let Some(mass) = c.mass {
                    m.mass = mass;
                }
                m
            }
        };
        m.validate()?;
        Ok(m)
    }
}
