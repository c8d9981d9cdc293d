//! Every fact the Rust side and the WGSL kernels share, defined once, here: constants,
//! the structs of the uniform and the per-replica tables, binding numbers and the slot
//! neighbour offsets. [`prelude`] writes them as WGSL in front of every kernel, so the
//! shaders cannot drift from Rust; `tests/shaders.rs` parses every assembled kernel with
//! naga and compares the struct layouts with these types.

use bytemuck::{Pod, Zeroable};

use crate::lattice::{SLOTS, SLOT_STEPS};
use crate::model::held::Held;
use crate::model::{BrokenCounts, INTACT, PREBROKEN};

pub use super::bindings::Binding;

/// Invocations per workgroup of the per-particle kernels (`WG`).
pub const WORKGROUP: u32 = 64;
/// Terms per partial sum of the energy kernel: fixed, since the partial sums (and so the
/// energies, to the last bit) depend on it.
pub const ENERGY_CHUNK: u32 = 64;
/// Bits of one slot's field in a slot-state word; three fields per `u32`.
pub const FIELD_BITS: u32 = 10;
/// Mask of one field.
pub const FIELD_MASK: u32 = (1 << FIELD_BITS) - 1;
/// Class index bits of a field: at most 256 classes per replica.
pub const CLASS_MASK: u32 = 0xff;
/// Field flag: the bond of this slot is broken.
pub const BROKEN: u32 = 0x100;
/// Field flag: the slot has a bond.
pub const PRESENT: u32 = 0x200;
/// Bit of the first slot-state word that marks a particle on an odd row.
pub const ODD_ROW_BIT: u32 = 30;
/// Index, in `break_args`, of the break list's length (0-2 are the indirect dispatch).
pub const BREAK_COUNT: u32 = 3;
/// Index, in `break_args`, of the flag a gather sets when a step's breaks overflow the
/// break list (only a windowed batch's list is shorter than its bonds; see
/// [`super::windows`]).
pub const BREAK_OVERFLOW: u32 = 4;
/// `u32` words of `break_args`.
pub const BREAK_ARGS_LEN: usize = 5;
/// [`GpuWindow::what`]: the window's particles (the per-particle kernels, the energy's
/// particle terms).
pub const WINDOW_PARTICLES: u32 = 1;
/// [`GpuWindow::what`]: the window's bonds (the break records, the energy's bond terms).
pub const WINDOW_BONDS: u32 = 2;
/// Largest indirect dispatch over the break list (the WebGPU minimum of
/// `max_compute_workgroups_per_dimension`); past it, invocations stride through the list.
pub const MAX_BREAK_GROUPS: u32 = 65535;
// A field holds a class index and the two flags; three fields fit below the row bit.
const _: () = assert!(CLASS_MASK & (BROKEN | PRESENT) == 0);
const _: () = assert!((CLASS_MASK | BROKEN | PRESENT) & !FIELD_MASK == 0);
const _: () = assert!(3 * FIELD_BITS <= ODD_ROW_BIT);

/// [`GpuDrive::flags`]: a tension test's grips hold their edges at this step.
pub const DRIVE_TENSION: u32 = 1;
/// [`GpuDrive::flags`]: viscous damping acts at this step.
pub const DRIVE_DAMPING: u32 = 2;
/// [`GpuDrive::flags`]: this step starts a tension stage after the first: the host
/// resets the velocities first, so the step before it does not drift.
pub const DRIVE_RESET: u32 = 4;
/// No grip particle.
pub const NO_GRIP: u32 = u32::MAX;
/// A bond of the shared bond table is one `u32`: its first particle `p` in the low bits,
/// its orientation (the slot of its second particle, `q = slot_neighbour(p, o)`) from
/// this bit on. So a sample of up to 2^30 particles has a table of 4 bytes a bond.
pub const BOND_SHIFT: u32 = 30;
/// Mask of a bond entry's particle.
pub const BOND_P_MASK: u32 = (1 << BOND_SHIFT) - 1;

/// The shared bond table's entry of a bond from `p` in orientation `o` (0..3).
pub fn bond_entry(p: u32, o: u32) -> u32 {
    debug_assert!(p <= BOND_P_MASK && o < 3);
    p | (o << BOND_SHIFT)
}

/// `u32` counters per replica in the `counts` buffer (see [`BrokenCounts::counters`]).
pub const COUNTS_PER_REPLICA: u32 = BrokenCounts::COUNTERS as u32;

/// The `u32` constants of [`prelude`], by their WGSL names.
pub fn constants() -> Vec<(&'static str, u32)> {
    vec![
        ("WG", WORKGROUP),
        ("ENERGY_CHUNK", ENERGY_CHUNK),
        ("INTACT", INTACT),
        ("PREBROKEN", PREBROKEN),
        ("NO_BOND", crate::lattice::NO_BOND),
        ("FIELD_BITS", FIELD_BITS),
        ("FIELD_MASK", FIELD_MASK),
        ("CLASS_MASK", CLASS_MASK),
        ("BROKEN", BROKEN),
        ("PRESENT", PRESENT),
        ("ODD_ROW_BIT", ODD_ROW_BIT),
        ("BREAK_COUNT", BREAK_COUNT),
        ("BREAK_OVERFLOW", BREAK_OVERFLOW),
        ("WINDOW_PARTICLES", WINDOW_PARTICLES),
        ("WINDOW_BONDS", WINDOW_BONDS),
        ("MAX_BREAK_GROUPS", MAX_BREAK_GROUPS),
        ("COUNTS_PER_REPLICA", COUNTS_PER_REPLICA),
        ("COUNT_TOTAL", BrokenCounts::TOTAL as u32),
        ("COUNT_KIND", BrokenCounts::KIND as u32),
        ("COUNT_ORIENTATION", BrokenCounts::ORIENTATION as u32),
        ("HELD_TOP", Held::TOP),
        ("HELD_BOTTOM", Held::BOTTOM),
        ("HELD_LEFT", Held::LEFT),
        ("HELD_RIGHT", Held::RIGHT),
        ("DRIVE_TENSION", DRIVE_TENSION),
        ("DRIVE_DAMPING", DRIVE_DAMPING),
        ("DRIVE_RESET", DRIVE_RESET),
        ("NO_GRIP", NO_GRIP),
        ("BOND_SHIFT", BOND_SHIFT),
        ("BOND_P_MASK", BOND_P_MASK),
    ]
}

/// Defines a `#[repr(C)]` struct shared with WGSL: the Rust type, its WGSL declaration
/// (`WGSL`) and its field offsets (`OFFSETS`, for the layout test), from one list.
macro_rules! gpu_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident as $wgsl:literal {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty => $wty:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty ),*
        }
        impl $name {
            /// The WGSL declaration of this struct.
            pub const WGSL: &'static str =
                concat!("struct ", $wgsl, " {\n", $( "    ", stringify!($field), ": ", $wty, ",\n", )* "}\n");
            /// WGSL name, fields and their byte offsets in the Rust type.
            pub fn layout() -> (&'static str, Vec<(&'static str, usize)>) {
                ($wgsl, vec![$( (stringify!($field), std::mem::offset_of!($name, $field)) ),*])
            }
        }
    };
}

gpu_struct! {
    /// The uniform of every kernel: sizes, load timing and integration constants of a batch.
    pub struct Params as "Params" {
        /// Particles per replica.
        n_particles: u32 => "u32",
        /// Bonds per replica.
        n_bonds: u32 => "u32",
        /// Replicas in the batch.
        n_replicas: u32 => "u32",
        /// First loaded particle.
        impact_first: u32 => "u32",
        /// Loaded particles.
        impact_width: u32 => "u32",
        /// Index step between loaded particles (1 along a row, `nx` down a column).
        impact_stride: u32 => "u32",
        /// Axis of the load: 0 = x, 1 = y.
        impact_axis: u32 => "u32",
        /// Sign of the load along its axis (into the sample).
        impact_sign: f32 => "f32",
        /// Steps whose loaded-particle velocities are recorded for the external work.
        ext_steps: u32 => "u32",
        /// Entries per replica of the pulse table (`ext_steps + 1`: steps 0..=ext_steps).
        pulse_len: u32 => "u32",
        /// Fixed edges ([`crate::model::held::Held::bits`]).
        held: u32 => "u32",
        /// 1 when rows wrap around (periodic left and right).
        periodic: u32 => "u32",
        /// `dt / 2m`.
        half_dt_over_m: f32 => "f32",
        /// Time step.
        dt: f32 => "f32",
        /// Workgroups per replica of the energy kernel.
        energy_groups: u32 => "u32",
        /// Particles per row.
        nx: u32 => "u32",
        /// Rows.
        ny: u32 => "u32",
        /// Steps the drive table covers (0..=steps + 1; 0 without tension or damping).
        drive_len: u32 => "u32",
        /// Grip particles per replica in the grip buffers (`2 max(nx, ny)`; 0 without
        /// tension).
        grip_stride: u32 => "u32",
        /// Steps of the grip record (0..=steps; 0 without tension).
        grip_steps: u32 => "u32",
        /// Padding (the per-particle dispatch's stride is the window's).
        _p2: u32 => "u32",
        /// 1 when a projectile may strike: the gather adds [`Binding::Contact`]'s forces.
        contact: u32 => "u32",
        /// Entries per replica of the drive ring (step `n` at `n % drive_ring`).
        drive_ring: u32 => "u32",
        /// Entries per step and replica of the recorded velocities (the widest patch).
        ext_width: u32 => "u32",
        /// The step at which the next patch's velocities are recorded too, in row
        /// `ext_steps + next_row` (`u32::MAX`: none follows; [`super::patches`]).
        next_at: u32 => "u32",
        /// See `next_at`.
        next_row: u32 => "u32",
        /// The next patch's first particle, width (0: none), stride, axis and sign.
        next_first: u32 => "u32",
        /// See `next_first`.
        next_width: u32 => "u32",
        /// See `next_first`.
        next_stride: u32 => "u32",
        /// See `next_first`.
        next_axis: u32 => "u32",
        /// See `next_first`.
        next_sign: f32 => "f32",
        /// Padding: `refs` starts at a multiple of 16 bytes.
        _p1: u32 => "u32",
        /// Reference vector of slot s (60 s degrees) in `.xy`; slots 3..5 are the exact
        /// negatives of 0..2.
        refs: [[f32; 4]; 6] => "array<vec4<f32>, 6>",
    }
}

gpu_struct! {
    /// What one dispatch covers and where its windowed buffers are bound from
    /// ([`super::windows`]): indices per replica, in particles, bonds or energy chunks.
    /// A kernel reads element `x` of a windowed array at `x - base`. A batch that fits one
    /// binding has one window over everything, with bases 0.
    pub struct GpuWindow as "Window" {
        /// First particle bound (of the per-particle arrays).
        p_base: u32 => "u32",
        /// First particle the window steps.
        p_begin: u32 => "u32",
        /// End of the particles it steps.
        p_end: u32 => "u32",
        /// Particles per layer of the per-particle dispatch (its x workgroups times `WG`):
        /// particle `p = p_begin + gid.x + gid.z stride`, so a window wider than one
        /// dispatch dimension runs in several layers along z.
        stride: u32 => "u32",
        /// First bond bound (of the per-bond arrays and the bond table).
        b_base: u32 => "u32",
        /// First bond the window owns.
        b_begin: u32 => "u32",
        /// End of the bonds it owns.
        b_end: u32 => "u32",
        /// First energy chunk bound (of the partial sums).
        g_base: u32 => "u32",
        /// First energy chunk of its energy dispatch.
        g_begin: u32 => "u32",
        /// End of those chunks.
        g_end: u32 => "u32",
        /// [`WINDOW_PARTICLES`], [`WINDOW_BONDS`] or both.
        what: u32 => "u32",
        /// Padding to 48 bytes.
        _p0: u32 => "u32",
    }
}

gpu_struct! {
    /// Per-replica constants.
    pub struct GpuReplica as "Replica" {
        /// Peak impact force, N.
        f_max: f32 => "f32",
        /// Index of the replica's first class in the class tables.
        class_base: u32 => "u32",
        /// Padding to 16 bytes.
        _p0: u32 => "u32",
        /// Padding to 16 bytes.
        _p1: u32 => "u32",
    }
}

gpu_struct! {
    /// What drives one replica at one step besides the pulse (`grips.wgsl`): a tension
    /// test's grips and viscous damping, from [`crate::model::tension::Tension::grip_motion`]
    /// and the stage's damping.
    pub struct GpuDrive as "Drive" {
        /// The grips' displacement since the stage started, `[parity][grip]` flattened
        /// (even low, even high, odd low, odd high).
        grip_u: [f32; 4] => "vec4<f32>",
        /// The grips' velocity, likewise.
        grip_v: [f32; 4] => "vec4<f32>",
        /// Strain rate of the tension test, 1/s (the affine field is `rate` times the
        /// site's offset).
        rate: f32 => "f32",
        /// Damping per step, `gamma dt`.
        damping: f32 => "f32",
        /// Tension axis: 0 = x, 1 = y.
        axis: u32 => "u32",
        /// [`DRIVE_TENSION`], [`DRIVE_DAMPING`], [`DRIVE_RESET`].
        flags: u32 => "u32",
    }
}

gpu_struct! {
    /// One bond class of one replica, in f32 (see [`crate::model::BondConstants`]).
    pub struct GpuClass as "BondClass" {
        /// `12 A / r0^2`.
        k12: f32 => "f32",
        /// `1 / r0^2`.
        inv_r0sq: f32 => "f32",
        /// Misfit strain measure of an undisplaced bond.
        eps0: f32 => "f32",
        /// Break strain measure (`f32::MAX` for "never").
        eps_c: f32 => "f32",
        /// `A`.
        a: f32 => "f32",
        /// [`crate::model::breaks::kind_index`] of the class.
        kind: u32 => "u32",
        /// Padding to 32 bytes.
        _p0: u32 => "u32",
        /// Padding to 32 bytes.
        _p1: u32 => "u32",
    }
}

/// A struct shared with WGSL as Rust lays it out.
#[derive(Clone, Debug)]
pub struct StructLayout {
    /// WGSL name.
    pub name: &'static str,
    /// Size, bytes.
    pub size: usize,
    /// Fields and their byte offsets.
    pub fields: Vec<(&'static str, usize)>,
}

/// The structs shared with WGSL.
pub fn struct_layouts() -> Vec<StructLayout> {
    let one = |(name, fields), size| StructLayout { name, size, fields };
    vec![
        one(Params::layout(), std::mem::size_of::<Params>()),
        one(GpuReplica::layout(), std::mem::size_of::<GpuReplica>()),
        one(GpuClass::layout(), std::mem::size_of::<GpuClass>()),
        one(GpuDrive::layout(), std::mem::size_of::<GpuDrive>()),
        one(GpuWindow::layout(), std::mem::size_of::<GpuWindow>()),
    ]
}

/// WGSL `neighbour(p, s, odd, nx)`: the particle in slot `s` of particle `p` on a row of
/// parity `odd`, from [`SLOT_STEPS`] (u32 arithmetic, which wraps as the index offsets
/// need); and `column_step(s, odd)`, the columns that slot moves (for the wrap of a
/// periodic lattice).
fn neighbour_fn() -> String {
    let mut s =
        String::from("fn neighbour(p: u32, s: u32, odd: u32, nx: u32) -> u32 {\n    switch s {\n");
    for (slot, step) in SLOT_STEPS.iter().enumerate() {
        let mut e = String::from("p");
        if step.odd_shift {
            e.push_str(" + odd");
        }
        match step.rows {
            1 => e.push_str(" + nx"),
            -1 => e.push_str(" - nx"),
            _ => {}
        }
        match step.columns {
            1 => e.push_str(" + 1u"),
            -1 => e.push_str(" - 1u"),
            _ => {}
        }
        s.push_str(&slot_case(slot, &e));
    }
    s.push_str("    }\n}\n");
    s.push_str("fn column_step(s: u32, odd: u32) -> i32 {\n    switch s {\n");
    for (slot, step) in SLOT_STEPS.iter().enumerate() {
        let mut e = format!("{}", step.columns);
        if step.odd_shift {
            e.push_str(" + i32(odd)");
        }
        s.push_str(&slot_case(slot, &e));
    }
    s.push_str("    }\n}\n");
    s
}

/// One arm of a `switch` over the slots: `case s` returning `e` (the last arm is
/// `default`, as WGSL requires one).
fn slot_case(slot: usize, e: &str) -> String {
    let case = if slot + 1 == SLOTS {
        "default".to_string()
    } else {
        format!("case {slot}u")
    };
    format!("        {case}: {{ return {e}; }}\n")
}

/// The WGSL every kernel starts with: the constants, binding numbers, shared structs and
/// the slot neighbour function, all written from the Rust definitions above.
pub fn prelude() -> String {
    let mut s = String::from("// Generated from src/engine/gpu/layout.rs: do not edit.\n");
    for (name, value) in constants() {
        s.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    for b in Binding::ALL {
        s.push_str(&format!(
            "const {}: u32 = {}u;\n",
            b.wgsl_name(),
            b.number()
        ));
    }
    for decl in [
        Params::WGSL,
        GpuReplica::WGSL,
        GpuClass::WGSL,
        GpuDrive::WGSL,
        GpuWindow::WGSL,
    ] {
        s.push_str(decl);
    }
    s.push_str(&neighbour_fn());
    // The bond law's flush hook (shaders/bond_law.wgsl): the 2D CPU engine keeps
    // subnormal numbers, so the identity.
    s.push_str("fn fl(x: f32) -> f32 {\n    return x;\n}\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prelude_declares_every_struct() {
        let p = prelude();
        assert!(p.contains("struct Params {\n    n_particles: u32,"));
        assert!(p.contains("refs: array<vec4<f32>, 6>,"));
        assert!(p.contains("const B_BREAK_LIST: u32 = 18u;"));
        assert!(p.contains("const B_PULSE: u32 = 19u;"));
        assert!(p.contains("case 2u: { return -1 + i32(odd); }"));
        assert!(p.contains("case 1u: { return p + odd + nx; }"));
    }
}
