//! Which vector instructions the CPU engine steps with, chosen at run time.

/// The vector instructions the CPU engine steps with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdWidth {
    /// AVX-512 (16 f32 lanes), with the row kernel of `cpu/wide/`.
    Avx512,
    /// AVX2 (8 f32 lanes), with the same row kernel in its registers.
    Avx2,
    /// What the compile target guarantees (SSE2 on x86_64, NEON on aarch64: 4 f32
    /// lanes; `bench/aarch64-check.sh` checks that an aarch64 build computes the x86_64
    /// build's results to the byte).
    Baseline,
}

impl SimdWidth {
    /// Name for outputs.
    pub fn name(self) -> &'static str {
        match self {
            SimdWidth::Avx512 => "avx512",
            SimdWidth::Avx2 => "avx2",
            SimdWidth::Baseline => "baseline",
        }
    }
}

/// The vector registers of the row kernel and the kicks of `cpu/wide/`, where the engine
/// steps with AVX-512 or AVX2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Width {
    /// AVX-512: 16 f32 or 8 f64 lanes.
    Zmm,
    /// AVX2 with FMA: 8 f32 or 4 f64 lanes.
    Ymm,
}

impl Width {
    /// The row kernel's registers for `simd` (none on the baseline, or off x86_64).
    pub fn of(simd: SimdWidth) -> Option<Width> {
        match simd {
            _ if !cfg!(target_arch = "x86_64") => None,
            SimdWidth::Avx512 => Some(Width::Zmm),
            SimdWidth::Avx2 => Some(Width::Ymm),
            SimdWidth::Baseline => None,
        }
    }
}

/// The widest path this CPU runs; `BRITTLE_SIMD=avx2` or `baseline` caps it (to compare
/// paths; every path computes the same IEEE operations, so results do not change).
pub fn simd_width() -> SimdWidth {
    static WIDTH: std::sync::OnceLock<SimdWidth> = std::sync::OnceLock::new();
    *WIDTH.get_or_init(|| detect(std::env::var("BRITTLE_SIMD").ok().as_deref()))
}

fn detect(cap: Option<&str>) -> SimdWidth {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        let avx2 = has!("avx2") && has!("fma");
        let avx512 =
            avx2 && has!("avx512f") && has!("avx512vl") && has!("avx512bw") && has!("avx512dq");
        match cap {
            Some("baseline") => SimdWidth::Baseline,
            Some("avx2") if avx2 => SimdWidth::Avx2,
            _ if avx512 => SimdWidth::Avx512,
            _ if avx2 => SimdWidth::Avx2,
            _ => SimdWidth::Baseline,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = cap;
        SimdWidth::Baseline
    }
}

/// Defines `fn $name(width, args..)`: `$inner(args..)` compiled for the vector
/// instructions `width` names (AVX-512, or AVX2 with FMA, on x86_64; else the baseline).
/// `$inner` must be `#[inline(always)]`, so that each copy is compiled with its target's
/// features; a closure or a call through a pointer would not inherit them. The copies run
/// the same IEEE operations, so the results do not depend on `width`.
macro_rules! simd_dispatch {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident<$T:ident: Real>($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
            = $inner:ident;
    ) => {
        $(#[$meta])*
        $vis fn $name<$T: Real>(
            width: $crate::engine::cpu::SimdWidth,
            $($arg: $ty),*
        ) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
                unsafe fn avx512<$T: Real>($($arg: $ty),*) $(-> $ret)? {
                    $inner($($arg),*)
                }
                #[target_feature(enable = "avx2,fma")]
                unsafe fn avx2<$T: Real>($($arg: $ty),*) $(-> $ret)? {
                    $inner($($arg),*)
                }
                match width {
                    // SAFETY: `width` comes from simd_width, which checked that the CPU
                    // has these features.
                    $crate::engine::cpu::SimdWidth::Avx512 => {
                        return unsafe { avx512($($arg),*) }
                    }
                    // SAFETY: as above.
                    $crate::engine::cpu::SimdWidth::Avx2 => return unsafe { avx2($($arg),*) },
                    $crate::engine::cpu::SimdWidth::Baseline => {}
                }
            }
            let _ = width;
            $inner($($arg),*)
        }
    };
}
pub(crate) use simd_dispatch;
