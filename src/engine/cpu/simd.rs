//! Which vector instructions the CPU engine steps with, chosen at run time.

/// The vector instructions the CPU engine steps with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdWidth {
    /// AVX-512 (16 f32 lanes).
    Avx512,
    /// AVX2 (8 f32 lanes).
    Avx2,
    /// What the compile target guarantees (SSE2 on x86_64, NEON on aarch64).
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
