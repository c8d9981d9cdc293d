//! Statistics per condition: mean, standard deviation and standard error over seeds.

use serde_json::Value;

use crate::experiments::records::RunRow;
use crate::experiments::study::Study;
use crate::outputs::files::CsvText;

/// Mean, sample standard deviation (n - 1) and standard error of the mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation; 0 for a single value.
    pub std: f64,
    /// `std / sqrt(n)`.
    pub sem: f64,
}

impl Stat {
    /// Statistics of `xs` (summed in the given order).
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        if n == 0 {
            return Stat {
                n,
                mean: f64::NAN,
                std: f64::NAN,
                sem: f64::NAN,
            };
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        let std = var.sqrt();
        Stat {
            n,
            mean,
            std,
            sem: std / (n as f64).sqrt(),
        }
    }
}

/// A summarised quantity: its column prefix and its value in a record (none where the
/// run has no such value: a strength without a tension test).
pub type Quantity = (&'static str, fn(&RunRow) -> Option<f64>);

/// The quantities summarised per condition; those no record has are left out.
pub const QUANTITIES: [Quantity; 8] = [
    ("n_d", |r| Some(r.n_broken as f64)),
    ("n_t", |r| Some(r.n_broken_total as f64)),
    ("gb", |r| Some(r.n_broken_gb as f64)),
    ("matrix", |r| Some(r.n_broken_matrix as f64)),
    ("fragments", |r| Some(r.n_fragments as f64)),
    ("largest_fragment", |r| Some(r.largest_fragment as f64)),
    ("strength_mpa", |r| r.strength_pa.map(|s| s * 1e-6)),
    ("residual_strength_mpa", |r| {
        r.residual_strength_pa.map(|s| s * 1e-6)
    }),
];

/// Whether any of `rows` has quantity `q`.
pub fn has(rows: &[RunRow], q: fn(&RunRow) -> Option<f64>) -> bool {
    rows.iter().any(|r| q(r).is_some())
}

/// Records of each condition, sorted by replica (so sums do not depend on finishing order).
pub fn by_condition<'a>(study: &Study, rows: &'a [RunRow]) -> Vec<Vec<&'a RunRow>> {
    let mut groups: Vec<Vec<&RunRow>> = vec![Vec::new(); study.conditions.len()];
    for r in rows {
        groups[r.condition].push(r);
    }
    for g in &mut groups {
        g.sort_by_key(|r| r.replica);
    }
    groups
}

/// Statistic of quantity `q` (an entry of [`QUANTITIES`]) over a condition's records.
pub fn stat(rows: &[&RunRow], q: fn(&RunRow) -> Option<f64>) -> Stat {
    Stat::of(&rows.iter().filter_map(|r| q(r)).collect::<Vec<_>>())
}

fn cell(v: Option<&Value>) -> String {
    match v {
        None => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    }
}

/// `conditions.csv`: per condition its settings, run count, and mean, std and sem of
/// N_d, N_t, broken GB and matrix bonds, fragments and the largest fragment, and (with
/// tension tests) strength and residual strength.
pub fn conditions_csv(study: &Study, rows: &[RunRow]) -> String {
    let keys = study.param_keys();
    let mut header = vec!["condition".to_string()];
    header.extend(keys.iter().cloned());
    header.push("runs".into());
    let quantities: Vec<Quantity> = QUANTITIES.into_iter().filter(|q| has(rows, q.1)).collect();
    for (q, _) in &quantities {
        header.extend([format!("{q}_mean"), format!("{q}_std"), format!("{q}_sem")]);
    }
    let mut w = CsvText::new(&header);
    for (c, group) in study.conditions.iter().zip(by_condition(study, rows)) {
        let mut cells = vec![c.index.to_string()];
        cells.extend(keys.iter().map(|k| cell(c.params.get(k))));
        cells.push(group.len().to_string());
        for &(_, q) in &quantities {
            let st = stat(&group, q);
            cells.extend([
                format!("{:.6}", st.mean),
                format!("{:.6}", st.std),
                format!("{:.6}", st.sem),
            ]);
        }
        w.row(&cells);
    }
    w.finish()
}

/// Mean broken-bond curves of one condition: (steps, N_d mean, N_d std, matrix mean, GB mean).
pub fn mean_series(group: &[&RunRow]) -> (Vec<u32>, Vec<Stat>, Vec<f64>, Vec<f64>) {
    let Some(first) = group.first() else {
        return (vec![], vec![], vec![], vec![]);
    };
    let steps = first.series.step.clone();
    let n = group.len() as f64;
    let mut nd = Vec::with_capacity(steps.len());
    let (mut m, mut g) = (vec![0.0; steps.len()], vec![0.0; steps.len()]);
    for i in 0..steps.len() {
        nd.push(Stat::of(
            &group
                .iter()
                .map(|r| r.series.n_broken[i] as f64)
                .collect::<Vec<_>>(),
        ));
        for r in group {
            m[i] += r.series.matrix[i] as f64 / n;
            g[i] += r.series.gb[i] as f64 / n;
        }
    }
    (steps, nd, m, g)
}

/// `mean_timeseries.csv`: per condition and observation step, the mean and std of N_d and
/// the mean broken matrix and GB bonds.
pub fn mean_timeseries_csv(study: &Study, rows: &[RunRow]) -> String {
    let mut w = CsvText::new(&[
        "condition",
        "step",
        "time_ns",
        "n_d_mean",
        "n_d_std",
        "matrix_mean",
        "gb_mean",
    ]);
    for (c, group) in study.conditions.iter().zip(by_condition(study, rows)) {
        let dt = study
            .runs
            .iter()
            .find(|r| r.condition == c.index)
            .map_or(0.0, |r| r.config.run.dt);
        let (steps, nd, m, g) = mean_series(&group);
        for i in 0..steps.len() {
            w.row(&[
                c.index.to_string(),
                steps[i].to_string(),
                crate::observers::time_ns_text(steps[i], dt),
                format!("{:.6}", nd[i].mean),
                format!("{:.6}", nd[i].std),
                format!("{:.6}", m[i]),
                format!("{:.6}", g[i]),
            ]);
        }
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_match_a_hand_computed_example() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sum of squares 32, sample variance 32/7.
        let s = Stat::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.n, 8);
        assert!((s.mean - 5.0).abs() < 1e-15);
        assert!((s.std - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert!((s.sem - (32.0f64 / 7.0).sqrt() / 8f64.sqrt()).abs() < 1e-12);
        let one = Stat::of(&[3.0]);
        assert_eq!((one.mean, one.std, one.sem), (3.0, 0.0, 0.0));
    }
}
