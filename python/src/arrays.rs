//! Library data as numpy arrays (each `Vec` becomes its array's memory, no copy).

use brittle::engine::{State, INTACT, PREBROKEN};
use brittle::observers::Cell;
use brittle::Sample;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Two per-particle components as one N x 2 array.
pub fn xy<'py>(py: Python<'py>, x: &[f64], y: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = x.iter().zip(y).flat_map(|(&a, &b)| [a, b]).collect();
    PyArray1::from_vec(py, flat).reshape([x.len(), 2])
}

/// A bond's break state as Python sees it: the step it broke, 0 for pre-broken, -1 for
/// intact.
pub fn break_step(s: u32) -> i64 {
    match s {
        INTACT => -1,
        PREBROKEN => 0,
        n => n as i64,
    }
}

/// Break states as an int64 array of [`break_step`] values.
pub fn break_steps<'py>(py: Python<'py>, states: &[u32]) -> Bound<'py, PyArray1<i64>> {
    PyArray1::from_vec(py, states.iter().map(|&s| break_step(s)).collect())
}

/// Reference sites, N x 2, m.
pub fn positions<'py>(py: Python<'py>, sample: &Sample) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let l = &sample.lattice;
    let (x, y): (Vec<f64>, Vec<f64>) = (0..l.n_particles())
        .map(|p| {
            let s = l.site(p);
            (s[0], s[1])
        })
        .unzip();
    xy(py, &x, &y)
}

/// `{"displacements": N x 2, "velocities": N x 2, "break_step": int64}`.
pub fn state_dict<'py>(
    py: Python<'py>,
    state: &State,
    states: &[u32],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("displacements", xy(py, &state.ux, &state.uy)?)?;
    d.set_item("velocities", xy(py, &state.vx, &state.vy)?)?;
    d.set_item("break_step", break_steps(py, states))?;
    Ok(d)
}

/// Time-series rows as numpy columns by name: counts as int64, times and energies as
/// float64 (a column holds one kind of value).
pub fn columns<'py, N: AsRef<str>>(
    py: Python<'py>,
    names: &[N],
    rows: &[Vec<Cell>],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (i, name) in names.iter().enumerate() {
        let name = name.as_ref();
        if matches!(rows.first().map(|r| r[i]), Some(Cell::Count(_))) {
            let v: Vec<i64> = rows
                .iter()
                .map(|r| match r[i] {
                    Cell::Count(n) => n as i64,
                    _ => unreachable!("a column holds one kind of value"),
                })
                .collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        } else {
            let v: Vec<f64> = rows
                .iter()
                .map(|r| match r[i] {
                    Cell::Time(x) | Cell::Energy(x) => x,
                    Cell::Count(n) => n as f64,
                })
                .collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
    }
    Ok(d)
}
