//! The bindings of the 2D kernels' group 0, by number: which buffer each is and the
//! `B_*` constant naming it in WGSL (written into the prelude by [`super::layout`]).

/// The storage and uniform buffers of a batch, by binding number in group 0. A kernel's
/// WGSL names its binding by the constant [`Binding::wgsl_name`] (`@binding(B_U)`), and
/// its bind group is built from the bindings naga finds it using.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Binding {
    /// Uniform [`Params`](super::layout::Params).
    Params = 0,
    /// Step counter.
    Ctrl,
    /// Displacements at the current step, `vec2<f32>` per particle per replica.
    U,
    /// Velocities at the current step.
    V,
    /// Velocities after the next step's first half kick, `v + (dt / 2m) f`.
    VHalf,
    /// Break state per bond per replica.
    BreakStep,
    /// Class index per bond per replica.
    BondClass,
    /// [`GpuClass`](super::layout::GpuClass) of every class of every replica.
    Classes,
    /// [`GpuReplica`](super::layout::GpuReplica) per replica.
    Replicas,
    /// Bond of each of a particle's 3 forward slots (shared; the bonds it holds).
    Slots,
    /// Each bond as [`bond_entry`](super::layout::bond_entry) (shared).
    Bonds,
    /// `v_y` of the impacted particles per recorded step.
    ExtV,
    /// Broken-bond counters.
    Counts,
    /// Energy partial sums.
    Partials,
    /// Slot states (class index, broken, present) per particle per replica.
    SlotState,
    /// `(k12, inv_r0sq, eps0, eps_c)` of every class of every replica.
    Laws,
    /// The other displacement buffer: the gather drifts into it.
    UNext,
    /// The break check's indirect dispatch and the break list's length.
    BreakArgs,
    /// Bonds (replica * bonds + bond) the gather found broken in this step.
    BreakList,
    /// Load per loaded particle at each step of the pulse, per replica, N.
    Pulse,
    /// [`GpuDrive`](super::layout::GpuDrive) per replica per step.
    Drive,
    /// Each site's offset from the affine field's centre, m (shared; see
    /// [`crate::model::tension::affine_offsets`]): along x per column on even then odd
    /// rows, then along y per row.
    Affine,
    /// Per replica and grip particle: its displacement along the axis where the stage
    /// started.
    GripStart,
    /// Per replica and grip particle: the force along the axis at this step.
    GripForce,
    /// Per step and replica: the grips' pull and power, `vec2<f32>`.
    GripRecord,
    /// Per particle per replica: a projectile's contact force this step, `vec4<f32>`
    /// (`x`, `y`, 1 where the particle is in contact, 0); the host writes it each step.
    Contact,
    /// Uniform [`GpuWindow`](super::layout::GpuWindow): what this dispatch covers.
    Window,
}

impl Binding {
    /// Every binding, in number order.
    pub const ALL: [Binding; 27] = [
        Binding::Params,
        Binding::Ctrl,
        Binding::U,
        Binding::V,
        Binding::VHalf,
        Binding::BreakStep,
        Binding::BondClass,
        Binding::Classes,
        Binding::Replicas,
        Binding::Slots,
        Binding::Bonds,
        Binding::ExtV,
        Binding::Counts,
        Binding::Partials,
        Binding::SlotState,
        Binding::Laws,
        Binding::UNext,
        Binding::BreakArgs,
        Binding::BreakList,
        Binding::Pulse,
        Binding::Drive,
        Binding::Affine,
        Binding::GripStart,
        Binding::GripForce,
        Binding::GripRecord,
        Binding::Contact,
        Binding::Window,
    ];

    /// Binding number.
    pub fn number(self) -> u32 {
        self as u32
    }

    /// The binding with number `n`, if any.
    pub fn from_number(n: u32) -> Option<Binding> {
        Self::ALL.get(n as usize).copied()
    }

    /// Name of the WGSL constant holding the number: `B_` and the name in upper snake case.
    pub fn wgsl_name(self) -> String {
        let mut s = String::from("B");
        for c in format!("{self:?}").chars() {
            if c.is_ascii_uppercase() {
                s.push('_');
            }
            s.push(c.to_ascii_uppercase());
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bindings_are_numbered_in_order_and_named() {
        for (i, b) in Binding::ALL.iter().enumerate() {
            assert_eq!(b.number() as usize, i);
            assert_eq!(Binding::from_number(i as u32), Some(*b));
        }
        assert_eq!(Binding::VHalf.wgsl_name(), "B_V_HALF");
        assert_eq!(Binding::UNext.wgsl_name(), "B_U_NEXT");
    }
}
