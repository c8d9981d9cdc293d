//! Stability limit of velocity Verlet on the lattice.

use crate::model::BondClass;

/// `omega_max^2 = 6 k / m` for the nearest-neighbour triangular lattice: the top of the
/// longitudinal branch at the M point of the Brillouin zone (checked by a zone scan in the
/// tests). A finite sample with free surfaces has no higher frequency, and a mix of classes
/// none above the stiffest class's.
pub const OMEGA_MAX_SQ_FACTOR: f64 = 6.0;

/// Largest stable time step `2 / omega_max`, s, using the stiffest class.
pub fn critical_time_step(classes: &[BondClass], mass: f64) -> f64 {
    let k_max = classes.iter().map(BondClass::stiffness).fold(0.0, f64::max);
    2.0 / (OMEGA_MAX_SQ_FACTOR * k_max / mass).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest eigenvalue of the dynamical matrix `sum_d 2 (1 - cos q.d) d d^T` (k/m = 1).
    fn top_eigenvalue(qx: f64, qy: f64) -> f64 {
        let h = 3f64.sqrt() / 2.0;
        let mut m = [0.0; 3]; // xx, xy, yy
        for d in [[1.0, 0.0], [0.5, h], [-0.5, h]] {
            let w = 2.0 * (1.0 - (qx * d[0] + qy * d[1]).cos());
            m[0] += w * d[0] * d[0];
            m[1] += w * d[0] * d[1];
            m[2] += w * d[1] * d[1];
        }
        let tr = m[0] + m[2];
        let det = m[0] * m[2] - m[1] * m[1];
        tr / 2.0 + (tr * tr / 4.0 - det).max(0.0).sqrt()
    }

    #[test]
    fn omega_max_factor_is_the_zone_maximum() {
        let mut best: f64 = 0.0;
        let n = 600;
        for a in 0..=n {
            for b in 0..=n {
                let (qx, qy) = (
                    -8.0 + 16.0 * a as f64 / n as f64,
                    -8.0 + 16.0 * b as f64 / n as f64,
                );
                best = best.max(top_eigenvalue(qx, qy));
            }
        }
        assert!(best <= OMEGA_MAX_SQ_FACTOR * (1.0 + 1e-12), "{best}");
        assert!(best >= OMEGA_MAX_SQ_FACTOR * (1.0 - 1e-3), "{best}");
    }
}
