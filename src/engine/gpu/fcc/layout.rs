//! Every fact the GPU engine's FCC kernels share with Rust, defined once: the padding and
//! forward slots of the fused step's layout ([`crate::engine::fcc::fused`], whose layout
//! the kernels use as it is), the uniform structs, the binding numbers. [`source`] writes
//! them as WGSL in front of each kernel; `tests/shaders.rs` parses the kernels with naga
//! and compares the structs' layouts with these types.

use bytemuck::{Pod, Zeroable};

use crate::engine::fcc::fused::layout::{Consts, ABSENT, PAD, PAD_JK, ROW_KINDS};
use crate::engine::fcc::fused::{forward_orientations, GRIP_CLASSES};
use crate::engine::fcc::observation::OBSERVE_CHUNK;
use crate::engine::{INTACT, PREBROKEN};
use crate::lattice::fcc::{FCC_NEIGHBOURS, FORWARD_SLOTS};
use crate::model::held::Held;

/// Invocations per workgroup (`WG`).
pub const WORKGROUP: u32 = 64;

/// Words of an observation's record per replica and chunk of particles
/// (`shaders/fcc_observe.wgsl`): `|v|^2` and the bonds' energy as f32 bits, then the
/// chunk's broken bonds as [`crate::model::BrokenCounts::counters`] (total, matrix,
/// boundary, three orientations).
pub const OBSERVE_WORDS: usize = 8;

/// Binding numbers of group 0 (group 1 binding 0 is the step's [`FccStepParams`]).
pub const BINDINGS: [(&str, u32); 17] = [
    ("B_PARAMS", 0),
    ("B_U", 1),
    ("B_U_NEXT", 2),
    ("B_V", 3),
    ("B_F", 4),
    ("B_LIMIT", 5),
    ("B_LIMIT_NEXT", 6),
    ("B_STATE", 7),
    ("B_LOADED", 8),
    ("B_EXT_V", 9),
    ("B_DRIVE_SITES", 10),
    ("B_GRIP_FORCE", 11),
    ("B_CONTACT", 12),
    ("B_BOUNDARY", 13),
    ("B_RECORDS", 14),
    ("B_NEAR", 15),
    ("B_HITS", 16),
];

/// The binding number of `name` in [`BINDINGS`].
pub fn binding(name: &str) -> u32 {
    BINDINGS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|&(_, b)| b)
        .expect("a binding of BINDINGS")
}

/// The kernels' constants of a run (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FccParams {
    /// `nx, ny, nz, w, h, n_particles, n_loaded, 0, 0, u_len, limit_len, n_replicas`
    /// (two spare words; u_len and limit_len: one replica's share of the displacement
    /// and limit buffers). A dispatch's grid and range are its [`FccWindow`]'s.
    pub sizes: [u32; 12],
    /// `k12, eps0, inv_r0sq, h (dt / 2m), dt, a` (the bonds' energy scale) and padding.
    pub law: [f32; 8],
    /// Each slot's vector (xyz).
    pub vectors: [[f32; 4]; FCC_NEIGHBOURS],
    /// Per kind of row: the 12 slots' partner offsets, then their limit offsets.
    pub offsets: [[i32; 4]; ROW_KINDS * 2 * FCC_NEIGHBOURS / 4],
    /// The fixed faces as [`Held::bits`] (`HELD_TOP`, ... in WGSL), the load's axis (0 x,
    /// 2 z: [`crate::sample_fcc::FccSample::load_axis`]), whether the rows wrap, whether a
    /// sphere may touch (the contact buffer holds every particle).
    pub flags: [u32; 4],
}

impl FccParams {
    /// WGSL declaration (checked against this type by `tests/shaders.rs`).
    pub const WGSL: &'static str = "struct FccParams {
    sizes: array<vec4<u32>, 3>,
    law: array<vec4<f32>, 2>,
    vectors: array<vec4<f32>, 12>,
    offsets: array<vec4<i32>, 36>,
    flags: vec4<u32>,
}
";

    /// The params of `n_replicas` replicas of a fused engine's constants `c` and energy
    /// scale `a` (every class's, [`crate::engine::fcc::FccFused::energy_scale`]) and arrays
    /// (`lens`: `u_len` displacements and `limit_len` limits each), `n_loaded` loaded
    /// particles each, with the fixed faces `held`, the load along `load_axis` and rows
    /// that wrap if `periodic`, and contacts of spheres if `spheres`.
    pub(crate) fn of(
        (c, a): (&Consts<f32>, f32),
        n_loaded: u32,
        lens: [u32; 2],
        n_replicas: u32,
        (held, load_axis, periodic, spheres): (Held, usize, bool, bool),
    ) -> Self {
        let sh = c.shape;
        let n = (sh.nx * sh.ny * sh.nz) as u32;
        let mut offsets = [[0i32; 4]; ROW_KINDS * 2 * FCC_NEIGHBOURS / 4];
        for (kind, o) in c.offsets.iter().enumerate() {
            for s in 0..FCC_NEIGHBOURS {
                let (a, b) = (kind * 24 + s, kind * 24 + 12 + s);
                offsets[a / 4][a % 4] = o.u[s] as i32;
                offsets[b / 4][b % 4] = o.limit[s] as i32;
            }
        }
        FccParams {
            sizes: [
                sh.nx as u32,
                sh.ny as u32,
                sh.nz as u32,
                sh.w as u32,
                sh.h as u32,
                n,
                n_loaded,
                0,
                0,
                lens[0],
                lens[1],
                n_replicas,
            ],
            law: [c.k12, c.eps0, c.inv_r0sq, c.h, c.dt, a, 0.0, 0.0],
            vectors: c.vectors.map(|v| [v[0], v[1], v[2], 0.0]),
            offsets,
            flags: [
                held.bits(),
                load_axis as u32,
                periodic as u32,
                spheres as u32,
            ],
        }
    }
}

/// One step's settings (a uniform at a dynamic offset, one entry per step of a
/// submission, then one for the opening kick). Each replica's load at the step is in the
/// loaded buffer ([`LoadEntry`]). The drive's part (the stage's grips and damping,
/// [`crate::engine::fcc::fused::DeviceDrive`]) is the same in every entry of a stage but
/// the grips' travel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FccStepParams {
    /// The step reached (recorded as a bond's break step).
    pub next: u32,
    /// 1 where the step drifts on to the next one (all but an advance's last).
    pub drift: u32,
    /// Row of `ext_v` for the loaded particles' half-kicked velocities, and (less one)
    /// of the loads and of the grips' force record.
    pub ext_row: u32,
    /// The tension axis (0, 1, 2; 3: none).
    pub axis: u32,
    /// 1 where the grips start from rest (their displacement is their travel).
    pub from_rest: u32,
    /// Grips of the stage.
    pub n_grips: u32,
    /// `damping dt` (0: none).
    pub damping: f32,
    /// Padding.
    pub pad: u32,
    /// Each grip class's travel at the step the drift reaches (the step after `next`; for
    /// the opening kick, `next`).
    pub travel: [[f32; 4]; GRIP_CLASSES / 4],
    /// Each grip class's velocity.
    pub grip_v: [[f32; 4]; GRIP_CLASSES / 4],
}

impl FccStepParams {
    /// WGSL declaration.
    pub const WGSL: &'static str = "struct FccStepParams {
    next: u32,
    drift: u32,
    ext_row: u32,
    axis: u32,
    from_rest: u32,
    n_grips: u32,
    damping: f32,
    pad: u32,
    travel: array<vec4<f32>, 3>,
    grip_v: array<vec4<f32>, 3>,
}
";
}

/// Where one dispatch works (group 1 binding 1: a uniform at a dynamic offset, one entry
/// per window of [`super::windows`]): the sites it steps, the observation chunks it sums,
/// the first element of its bound range of each windowed array (which every index
/// subtracts), and its grid. A batch that fits one binding has one window over everything
/// (bases 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct FccWindow {
    /// First site it steps and the end, as `replica * n_particles + p`.
    pub p_begin: u32,
    /// End of its sites.
    pub p_end: u32,
    /// First observation chunk it sums and the end, as `replica * chunks + g`.
    pub g_begin: u32,
    /// End of its chunks.
    pub g_end: u32,
    /// First bound element of the per-component arrays (`u`, `u_next`, `v`, `f`).
    pub u_base: u32,
    /// First bound element of the per-limit arrays (`limit`, `limit_next`, `state`).
    pub l_base: u32,
    /// First bound element (a `vec4`) of the contacts.
    pub c_base: u32,
    /// Sites per row of its grid (x workgroups times `WG`) and per layer of rows: site
    /// `p_begin + gid.x + gid.y stride + gid.z layer`.
    pub stride: u32,
    /// Sites per layer of rows of its grid.
    pub layer: u32,
    /// Padding to 48 bytes.
    pub pad: [u32; 3],
}

impl FccWindow {
    /// WGSL declaration (checked against this type by `tests/shaders.rs`).
    pub const WGSL: &'static str = "struct FccWindow {
    p_begin: u32,
    p_end: u32,
    g_begin: u32,
    g_end: u32,
    u_base: u32,
    l_base: u32,
    c_base: u32,
    stride: u32,
    layer: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}
";
}

/// One replica's load at one step of a submission: in the loaded buffer after its
/// `n_particles` entries, at `n_particles + 2 * (step_in_submission * n_replicas +
/// replica)`, as two u32.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LoadEntry {
    /// The force on each loaded particle, N, as f32 bits.
    pub force_bits: u32,
    /// 1 where the load acts (the force, in f64, is not 0), as on the CPU.
    pub acts: u32,
}

impl LoadEntry {
    /// The entry of a force `load` (the pulse's value, f64).
    pub fn of(load: f64) -> Self {
        LoadEntry {
            force_bits: (load as f32).to_bits(),
            acts: u32::from(load != 0.0),
        }
    }
}

/// How a kernel uses a binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// A uniform buffer.
    Uniform,
    /// A read-only storage buffer.
    Read,
    /// A read-write storage buffer.
    ReadWrite,
}

/// The FCC kernels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FccKernel {
    /// The opening half kick and drift of an advance.
    KickDrift,
    /// One step: forces over the 12 slots, breaks, load, kicks, drift.
    Step,
    /// An observation's sums and counts, per chunk of particles.
    Observe,
    /// The particles within reach of a sphere, listed with their displacements.
    Near,
}

impl FccKernel {
    /// Every kernel.
    pub const ALL: [FccKernel; 4] = [
        FccKernel::KickDrift,
        FccKernel::Step,
        FccKernel::Observe,
        FccKernel::Near,
    ];

    /// Name, as in `shaders/NAME.wgsl`.
    pub fn name(self) -> &'static str {
        match self {
            FccKernel::KickDrift => "fcc_kick_drift",
            FccKernel::Step => "fcc_step",
            FccKernel::Observe => "fcc_observe",
            FccKernel::Near => "fcc_near",
        }
    }

    /// Its bindings of group 0 and how it uses each (the host's bind group layouts). Every
    /// kernel also has group 1: binding 0 the step's [`FccStepParams`], binding 1 its
    /// [`FccWindow`], each at a dynamic offset.
    pub fn bindings(self) -> &'static [(&'static str, Access)] {
        use Access::{Read, ReadWrite, Uniform};
        match self {
            FccKernel::KickDrift => &[
                ("B_PARAMS", Uniform),
                ("B_U", ReadWrite),
                ("B_V", ReadWrite),
                ("B_F", Read),
                ("B_LOADED", Read),
                ("B_EXT_V", ReadWrite),
                ("B_DRIVE_SITES", Read),
            ],
            FccKernel::Step => &[
                ("B_PARAMS", Uniform),
                ("B_U", Read),
                ("B_U_NEXT", ReadWrite),
                ("B_V", ReadWrite),
                ("B_F", ReadWrite),
                ("B_LIMIT", Read),
                ("B_LIMIT_NEXT", ReadWrite),
                ("B_STATE", ReadWrite),
                ("B_LOADED", Read),
                ("B_EXT_V", ReadWrite),
                ("B_DRIVE_SITES", Read),
                ("B_GRIP_FORCE", ReadWrite),
                ("B_CONTACT", Read),
            ],
            FccKernel::Observe => &[
                ("B_PARAMS", Uniform),
                ("B_U", Read),
                ("B_V", Read),
                ("B_LIMIT", Read),
                ("B_STATE", Read),
                ("B_BOUNDARY", Read),
                ("B_RECORDS", ReadWrite),
            ],
            FccKernel::Near => &[
                ("B_PARAMS", Uniform),
                ("B_U", Read),
                ("B_NEAR", Read),
                ("B_HITS", ReadWrite),
            ],
        }
    }

    /// The kernel's whole WGSL source: the prelude, the bond law, the site, the grips
    /// (the kick and the step), the kernel.
    pub fn source(self) -> String {
        let mut s = prelude();
        s.push_str(crate::engine::gpu::kernels::BOND_LAW);
        s.push_str(include_str!("../../../../shaders/fcc_site.wgsl"));
        if matches!(self, FccKernel::KickDrift | FccKernel::Step) {
            s.push_str(include_str!("../../../../shaders/fcc_grips.wgsl"));
        }
        s.push_str(match self {
            FccKernel::KickDrift => include_str!("../../../../shaders/fcc_kick_drift.wgsl"),
            FccKernel::Step => include_str!("../../../../shaders/fcc_step.wgsl"),
            FccKernel::Observe => include_str!("../../../../shaders/fcc_observe.wgsl"),
            FccKernel::Near => include_str!("../../../../shaders/fcc_near.wgsl"),
        });
        s
    }
}

/// The constants, bindings and structs as WGSL.
pub fn prelude() -> String {
    let mut s = String::from("// Generated from src/engine/gpu/fcc/layout.rs: do not edit.\n");
    for (name, value) in [
        ("WG", WORKGROUP),
        ("PAD", PAD as u32),
        ("PAD_JK", PAD_JK as u32),
        ("HELD_TOP", Held::TOP),
        ("HELD_BOTTOM", Held::BOTTOM),
        ("HELD_LEFT", Held::LEFT),
        ("HELD_RIGHT", Held::RIGHT),
        ("LOAD_WORDS", (std::mem::size_of::<LoadEntry>() / 4) as u32),
        ("GRIP_CLASSES", GRIP_CLASSES as u32),
        ("INTACT", INTACT),
        ("PREBROKEN", PREBROKEN),
        ("OBSERVE_CHUNK", OBSERVE_CHUNK as u32),
        ("OBSERVE_WORDS", OBSERVE_WORDS as u32),
    ] {
        s.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    for (name, b) in BINDINGS {
        s.push_str(&format!("const {name}: u32 = {b}u;\n"));
    }
    s.push_str(&format!("const ABSENT: f32 = {ABSENT:.1};\n"));
    // Each slot's forward number (into FORWARD_SLOTS), or 6 for a slot whose bond the
    // partner holds.
    let forward: Vec<String> = (0..FCC_NEIGHBOURS)
        .map(|s| {
            let f = FORWARD_SLOTS.iter().position(|&x| x == s).unwrap_or(6);
            format!("{f}u")
        })
        .collect();
    s.push_str(&format!(
        "const FORWARD: array<u32, 12> = array<u32, 12>({});\n",
        forward.join(", ")
    ));
    s.push_str(&format!(
        "const FORWARD_SLOTS: array<u32, 6> = array<u32, 6>({});\n",
        FORWARD_SLOTS.map(|x| format!("{x}u")).join(", ")
    ));
    // Each forward slot's in-plane orientation as the counts take it (3: between layers).
    s.push_str(&format!(
        "const ORIENTATION: array<u32, 6> = array<u32, 6>({});\n",
        forward_orientations().map(|x| format!("{x}u")).join(", ")
    ));
    s.push_str(FccParams::WGSL);
    s.push_str(FccStepParams::WGSL);
    s.push_str(FccWindow::WGSL);
    // The FCC CPU engine's threads flush subnormal results to zero (FTZ/DAZ): every
    // result the kernels compute goes through this, so a device that keeps subnormals
    // gets the CPU's numbers (x * 0 keeps the sign, as FTZ does).
    s.push_str(&format!(
        "fn fl(x: f32) -> f32 {{\n    return select(x, x * 0.0, abs(x) < {:e});\n}}\n",
        f32::MIN_POSITIVE
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::BrokenCounts;

    #[test]
    fn the_prelude_states_the_layout() {
        let p = prelude();
        assert!(p.contains("const PAD: u32 = 2u;"));
        assert!(p.contains("const ABSENT: f32 = -1.0;"));
        assert!(p.contains("const LOAD_WORDS: u32 = 2u;"));
        // The smallest normal f32, written so that WGSL reads it back exactly.
        let min = format!("abs(x) < {:e});", f32::MIN_POSITIVE);
        assert!(p.contains(&min), "the flush of subnormals");
        assert_eq!(
            min[9..min.len() - 2].parse::<f32>().unwrap(),
            f32::MIN_POSITIVE
        );
        assert!(p.contains("array<u32, 12>(0u, 1u, 2u, 6u, 6u, 6u, 3u, 4u, 5u, 6u, 6u, 6u)"));
        assert_eq!(
            std::mem::size_of::<FccParams>(),
            48 + 32 + 12 * 16 + 36 * 16 + 16
        );
        assert_eq!(std::mem::size_of::<FccStepParams>(), 32 + 2 * 48);
        assert_eq!(std::mem::size_of::<FccWindow>(), 48);
        assert!(p.contains("const GRIP_CLASSES: u32 = 12u;"));
        assert_eq!(std::mem::size_of::<LoadEntry>(), 8);
        assert_eq!(binding("B_EXT_V"), 9);
        assert_eq!(binding("B_GRIP_FORCE"), 11);
        assert_eq!(binding("B_RECORDS"), 14);
        assert!(p.contains(
            "const FORWARD_SLOTS: array<u32, 6> = array<u32, 6>(0u, 1u, 2u, 6u, 7u, 8u);"
        ));
        // Forward slots 0-2 lie in the layer at 0, 60 and 120 degrees (orientations 0,
        // +60, -60); 6-8 reach the layer above (3: counted in the total and kind only).
        assert!(
            p.contains("const ORIENTATION: array<u32, 6> = array<u32, 6>(0u, 1u, 2u, 3u, 3u, 3u);")
        );
        assert!(p.contains("const OBSERVE_CHUNK: u32 = 64u;"));
        assert_eq!(2 + BrokenCounts::ORIENTATION + 3, OBSERVE_WORDS);
    }
}
