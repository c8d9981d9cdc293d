//! The impact load of MODEL.md section 4: a triangular force pulse in +Y on the centre
//! particles of row 0.

use serde::{Deserialize, Serialize};

use crate::error::{num, Error, Result};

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
    pub fn new(
        nx: usize,
        f_max: f64,
        width: usize,
        center: Option<f64>,
        rise_steps: u32,
        fall_steps: u32,
    ) -> Result<Self> {
        if !f_max.is_finite() || f_max < 0.0 {
            return Err(Error::config(
                "impact.f_max",
                format!("must be a finite number >= 0 N, got {}", num(f_max)),
            ));
        }
        if width == 0 || width > nx {
            return Err(Error::config(
                "impact.width",
                format!("must be between 1 and lattice.nx = {nx} columns, got {width}"),
            ));
        }
        let center = center.unwrap_or((nx as f64 - 1.0) / 2.0);
        let first = (center - (width as f64 - 1.0) / 2.0).round();
        // Compared as floats: a huge centre must not wrap around as an integer.
        if !center.is_finite() || first < 0.0 || first + width as f64 > nx as f64 {
            return Err(Error::config(
                "impact.center",
                format!(
                    "puts loaded columns outside the row: with width {width} it must be between {} and {}, got {}",
                    (width as f64 - 1.0) / 2.0,
                    nx as f64 - 1.0 - (width as f64 - 1.0) / 2.0,
                    num(center)
                ),
            ));
        }
        if rise_steps == 0 && fall_steps == 0 {
            return Err(Error::config(
                "impact.rise_steps",
                "rise_steps and fall_steps are both 0; at least one must be 1 or more",
            ));
        }
        Ok(Impact {
            f_max,
            first_column: first as usize,
            width,
            rise_steps,
            fall_steps,
        })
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
        } else if n - r < f {
            // `n - r` rather than `r + f`, which can overflow u32 (as in shaders/common.wgsl).
            self.f_max * (f - (n - r)) as f64 / f as f64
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
    fn long_pulses_do_not_overflow() {
        let i = Impact::new(100, 1.0, 10, None, u32::MAX, 1).unwrap();
        assert_eq!(i.force_at(u32::MAX), 1.0);
        let j = Impact::new(100, 1.0, 10, None, u32::MAX, u32::MAX).unwrap();
        assert_eq!(j.force_at(u32::MAX), 1.0);
        assert!(j.force_at(10) > 0.0);
        for c in [1e19, 1.8446744073709552e19, 1e20, 1e300, -1e300] {
            let e = Impact::new(100, 1.0, 10, Some(c), 250, 250).unwrap_err();
            assert!(e.to_string().contains("impact.center"), "{c}: {e}");
        }
    }

    #[test]
    fn rejects_width_beyond_lattice() {
        let e = Impact::new(20, 0.3, 30, None, 250, 250).unwrap_err();
        assert!(e.to_string().contains("impact.width"));
    }
}
