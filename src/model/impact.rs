//! The impact load of MODEL.md section 4: a triangular force pulse in +Y on the centre
//! particles of row 0.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Resolved impact: which particles of row 0 are loaded and the pulse shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Impact {
    /// Peak force per loaded particle, N.
    pub f_max: f64,
    /// First loaded column of row 0.
    pub first_column: usize,
    /// Number of loaded columns.
    pub width: usize,
    /// Steps from 0 to the peak.
    pub rise_steps: u32,
    /// Steps from the peak back to 0.
    pub fall_steps: u32,
}

impl Impact {
    /// Places `width` loaded columns centred on column position `center` (default: the
    /// middle of the row, so 45..=54 for 10 of 100 columns).
    pub fn new(nx: usize, f_max: f64, width: usize, center: Option<f64>, rise_steps: u32, fall_steps: u32) -> Result<Self> {
        if !f_max.is_finite() || f_max < 0.0 {
            return Err(Error::config("impact.f_max", format!("must be a finite number >= 0 N, got {f_max}")));
        }
        if width == 0 || width > nx {
            return Err(Error::config(
                "impact.width",
                format!("must be between 1 and lattice.nx = {nx} columns, got {width}"),
            ));
        }
        let center = center.unwrap_or((nx as f64 - 1.0) / 2.0);
        let first = (center - (width as f64 - 1.0) / 2.0).round();
        if !center.is_finite() || first < 0.0 || first as usize + width > nx {
            return Err(Error::config(
                "impact.center",
                format!(
                    "puts loaded columns outside the row: with width {width} it must be between {} and {}, got {center}",
                    (width as f64 - 1.0) / 2.0,
                    nx as f64 - 1.0 - (width as f64 - 1.0) / 2.0
                ),
            ));
        }
        if rise_steps + fall_steps == 0 {
            return Err(Error::config("impact.rise_steps", "rise_steps + fall_steps must be at least 1"));
        }
        Ok(Impact { f_max, first_column: first as usize, width, rise_steps, fall_steps })
    }

    /// Force per loaded particle at step `n` (time `n dt`), N.
    pub fn force_at(&self, n: u32) -> f64 {
        let (r, f) = (self.rise_steps, self.fall_steps);
        if n <= r {
            if r == 0 {
                self.f_max
            } else {
                self.f_max * n as f64 / r as f64
            }
        } else if n < r + f {
            self.f_max * (r + f - n) as f64 / f as f64
        } else {
            0.0
        }
    }

    /// Particle indices of the loaded sites (row 0, so index = column).
    pub fn particles(&self) -> std::ops::Range<usize> {
        self.first_column..self.first_column + self.width
    }

    /// Step of the pulse peak.
    pub fn peak_step(&self) -> u32 {
        self.rise_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_pulse_shape_and_columns() {
        let i = Impact::new(100, 0.375, 10, None, 250, 250).unwrap();
        assert_eq!(i.particles(), 45..55);
        assert_eq!(i.force_at(0), 0.0);
        assert!((i.force_at(125) - 0.1875).abs() < 1e-15);
        assert_eq!(i.force_at(250), 0.375);
        assert!((i.force_at(375) - 0.1875).abs() < 1e-15);
        assert_eq!(i.force_at(500), 0.0);
        assert_eq!(i.force_at(4000), 0.0);
    }

    #[test]
    fn rejects_width_beyond_lattice() {
        let e = Impact::new(20, 0.3, 30, None, 250, 250).unwrap_err();
        assert!(e.to_string().contains("impact.width"));
    }
}
