//! The XML pieces of the VTK files both lattices write (`.vtu` arrays, cells, the `.pvd`
//! collection): [`super`] for the triangle, [`crate::outputs::fcc_export`] for fcc.

use std::fmt::{self, Write as _};

use super::frame_file;
use crate::engine::{INTACT, PREBROKEN};

/// `VTK_LINE` and `VTK_VERTEX`, VTK's cell type codes.
const VTK_LINE: u8 = 3;
const VTK_VERTEX: u8 = 1;

/// [`time_ns`] of `step` with time step `dt` (s).
pub(crate) fn step_time_ns(dt: f64, step: u32) -> f64 {
    let t = step as f64 * dt * 1e9;
    format!("{t:.12e}").parse().expect("a formatted f64 parses")
}

/// The start of a `.vtu` file up to its `Piece`: the XML declaration, `comment` (what the
/// file holds and its units), the field data ParaView reads the time from (`TimeValue`,
/// `time_ns` = `t`, and `step`), then a piece of `points` points and `cells` cells.
pub(crate) fn write_vtu_start<W: fmt::Write>(
    out: &mut W,
    comment: &str,
    (t, step): (f64, u32),
    points: usize,
    cells: usize,
) {
    let _ = writeln!(out, "<?xml version=\"1.0\"?>\n<!-- {comment} -->");
    let _ = out.write_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n<FieldData>\n");
    for name in ["TimeValue", "time_ns"] {
        let _ = writeln!(out, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"1\" format=\"ascii\">\n{t}\n</DataArray>");
    }
    let _ = writeln!(
        out,
        "<DataArray type=\"Int32\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">\n{step}\n</DataArray>\n</FieldData>\n<Piece NumberOfPoints=\"{points}\" NumberOfCells=\"{cells}\">"
    );
}

/// Appends one `DataArray` of `n` tuples of `components` values each; `value` writes
/// tuple `i` (values separated by spaces).
pub(crate) fn data_array<W: fmt::Write>(
    out: &mut W,
    ty: &str,
    name: &str,
    components: usize,
    n: usize,
    mut value: impl FnMut(&mut W, usize),
) {
    let _ = writeln!(
        out,
        "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">"
    );
    for i in 0..n {
        value(out, i);
        let _ = out.write_char('\n');
    }
    let _ = out.write_str("</DataArray>\n");
}

/// The per-cell arrays of `bond_class.len()` bond cells and then `n` particle cells, with
/// the bonds' break states (the 2D and the FCC `.vtu` alike).
pub(crate) fn write_cell_data<W: fmt::Write>(
    out: &mut W,
    n: usize,
    bond_class: &[u8],
    break_steps: &[u32],
) {
    let nb = bond_class.len();
    let bond = |c: usize| (c < nb).then_some(c);
    let _ = out.write_str("<CellData>\n");
    data_array(out, "Int32", "bond", 1, nb + n, |o, c| {
        let _ = write!(o, "{}", bond(c).map_or(-1, |b| b as i64));
    });
    data_array(out, "Int32", "bond_class", 1, nb + n, |o, c| {
        let _ = write!(o, "{}", bond(c).map_or(-1, |b| bond_class[b] as i64));
    });
    data_array(out, "Int32", "broken", 1, nb + n, |o, c| {
        let _ = write!(
            o,
            "{}",
            bond(c).map_or(0, |b| (break_steps[b] != INTACT) as u8)
        );
    });
    data_array(out, "Int32", "break_step", 1, nb + n, |o, c| {
        let v: i64 = match bond(c).map(|b| break_steps[b]) {
            None | Some(INTACT) => -1,
            Some(PREBROKEN) => 0,
            Some(s) => s as i64,
        };
        let _ = write!(o, "{v}");
    });
    let _ = out.write_str("</CellData>\n");
}

/// The `offsets` and `types` arrays of `nb` line cells and then `n` vertex cells.
pub(crate) fn write_offsets_and_types<W: fmt::Write>(out: &mut W, nb: usize, n: usize) {
    data_array(out, "Int64", "offsets", 1, nb + n, |o, c| {
        // A line has two points, a vertex one: the end of cell c in the connectivity.
        let end = if c < nb {
            2 * (c + 1)
        } else {
            2 * nb + (c - nb) + 1
        };
        let _ = write!(o, "{end}");
    });
    data_array(out, "UInt8", "types", 1, nb + n, |o, c| {
        let _ = write!(o, "{}", if c < nb { VTK_LINE } else { VTK_VERTEX });
    });
}

/// [`pvd`] of the frames at `steps` of a run with time step `dt` (s).
pub(crate) fn pvd_of(dt: f64, steps: &[u32]) -> String {
    pvd_of_files(dt, steps, frame_file)
}

/// [`pvd_of`] of the files `file(step)` (in the same folder).
pub(crate) fn pvd_of_files(dt: f64, steps: &[u32], file: fn(u32) -> String) -> String {
    let mut out = String::from(
        // The comment comes after the root's start: OVITO does not recognise a collection
        // whose root follows a comment.
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<!-- brittle run: timestep in ns -->\n<Collection>\n",
    );
    for &s in steps {
        let _ = writeln!(
            out,
            "<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            step_time_ns(dt, s),
            file(s)
        );
    }
    out.push_str("</Collection>\n</VTKFile>\n");
    out
}
