//! The instruction set of the hot loops, chosen at run time.
//!
//! The crate is compiled for baseline x86-64 (SSE2), so one build (one
//! wheel) runs on every x86-64 CPU. The hot loops are written once, generic
//! over `const FMA: bool`, as a `Kernel`, and `dispatch` runs each of them
//! in one of two compiled copies:
//!
//! - `FMA = true` inside a function compiled for AVX2 and FMA (the x86-64-v3
//!   level: Intel from Haswell, 2013, AMD from Excavator, 2015, though not
//!   every low-end or virtual CPU), where the kernels' `fma` is one `vfmadd`
//!   instruction and the `[f64; 4]` of a rational 3-D control point one AVX2
//!   register;
//! - `FMA = false` in baseline code, where a product and a sum are two
//!   instructions (`f64::mul_add` would be a slow library call there).
//!
//! A third copy, also with `FMA = true`, is compiled for AVX-512 (x86-64-v4):
//! the same arithmetic, so the same bits as the AVX2+FMA copy, with 32 vector
//! registers and 8-wide vectors.
//!
//! The choice is made once per kernel call (a chunk of points or a row of a
//! grid, never per point): one load of a cached value and a branch.
//! `BSOLID_SIMD=baseline` (or `avx2`) in the environment, read once per
//! process, caps the choice on any CPU: `baseline` gives the same bits as a
//! CPU without FMA, and lets the tests run that copy here.
//!
//! This module holds the core's only `unsafe` code: calling a copy compiled
//! with `#[target_feature]`, allowed only after the CPU was seen to have
//! those features (std's `is_x86_feature_detected!`, which also checks that
//! the operating system saves the AVX registers).
#![allow(unsafe_code)]

use std::sync::OnceLock;

/// A hot loop compiled twice (see the [module](self) docs).
///
/// `run` must be `#[inline(always)]`, and so must every function it calls
/// with `FMA = true`: code is compiled for AVX2 and FMA only where it is
/// inlined into the dispatcher's AVX2+FMA function. (A call left out of line
/// would still be correct, `f64::mul_add` being exact everywhere, but slow.)
pub(crate) trait Kernel {
    /// What the loop returns.
    type Output;
    /// Whether the AVX-512 copy runs where the CPU has it; by default the
    /// AVX2+FMA copy runs there too: a kernel opts in where it was measured
    /// faster (docs/architecture.md, "Build flags").
    const USE_AVX512: bool = false;
    /// The loop, with products accumulated by fused multiply-adds when `FMA`.
    fn run<const FMA: bool>(self) -> Self::Output;
}

/// The instruction sets that the kernels are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Baseline code (SSE2 on x86-64), separate multiplies and adds.
    Baseline,
    /// AVX2 and fused multiply-adds (x86-64-v3).
    Avx2Fma,
    /// AVX-512 (F, VL, DQ, BW) besides AVX2 and FMA (x86-64-v4): 32 vector
    /// registers, and 8-wide vectors where a loop is long enough.
    Avx512,
    /// Tests only: the `FMA = true` copy in baseline code (`f64::mul_add` by
    /// the library, slow but exact), the reference for the other fused
    /// copies' bits.
    #[cfg(test)]
    FusedInBaseline,
}

impl Isa {
    /// The name used in messages and benchmarks (and by `BSOLID_SIMD`).
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2Fma => "avx2",
            Isa::Avx512 => "avx512",
            #[cfg(test)]
            Isa::FusedInBaseline => "fused in baseline code",
        }
    }
}

/// Whether this CPU (and its operating system) runs code for `isa` (the
/// answer is cached by std).
#[inline]
pub fn cpu_has(isa: Isa) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        match isa {
            Isa::Avx2Fma => has!("avx2") && has!("fma"),
            Isa::Avx512 => {
                has!("avx2")
                    && has!("fma")
                    && has!("avx512f")
                    && has!("avx512vl")
                    && has!("avx512dq")
                    && has!("avx512bw")
            }
            _ => true,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        !matches!(isa, Isa::Avx2Fma | Isa::Avx512)
    }
}

/// The instruction set this process runs its kernels on: the best this CPU
/// has, at most the one named by `BSOLID_SIMD` (`baseline`, `avx2` or
/// `avx512`; unset or any other value: no cap). Decided on first use.
pub fn isa() -> Isa {
    static ISA: OnceLock<Isa> = OnceLock::new();
    *ISA.get_or_init(|| {
        let cap = std::env::var("BSOLID_SIMD").unwrap_or_default();
        [Isa::Avx512, Isa::Avx2Fma]
            .into_iter()
            .filter(|&i| cap != "baseline" && !(cap == "avx2" && i == Isa::Avx512))
            .find(|&i| cpu_has(i))
            .unwrap_or(Isa::Baseline)
    })
}

/// Runs `k` on the instruction set of this process ([`isa`]).
#[inline]
pub(crate) fn dispatch<K: Kernel>(k: K) -> K::Output {
    run_on(isa(), k)
}

/// Runs `k` on `isa`, or on the best set below it that this CPU has.
#[inline]
pub(crate) fn run_on<K: Kernel>(isa: Isa, k: K) -> K::Output {
    match isa {
        Isa::Baseline => k.run::<false>(),
        #[cfg(test)]
        Isa::FusedInBaseline => k.run::<true>(),
        // SAFETY: `run_avx512` enables only the features that `cpu_has`
        // has just found on this CPU (and its operating system).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 if K::USE_AVX512 && cpu_has(Isa::Avx512) => unsafe { run_avx512(k) },
        // a build for a CPU with FMA (`-C target-cpu=native`) needs no check
        _ if cfg!(target_feature = "fma") => k.run::<true>(),
        // SAFETY: as above, for `run_avx2_fma`
        #[cfg(target_arch = "x86_64")]
        _ if cpu_has(Isa::Avx2Fma) => unsafe { run_avx2_fma(k) },
        _ => k.run::<false>(),
    }
}

/// `k` compiled for AVX2 and FMA (its `run` is inlined here).
///
/// # Safety
///
/// The CPU must support them: `cpu_has(Isa::Avx2Fma)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2_fma<K: Kernel>(k: K) -> K::Output {
    k.run::<true>()
}

/// `k` compiled for AVX-512 (its `run` is inlined here).
///
/// # Safety
///
/// The CPU must support them: `cpu_has(Isa::Avx512)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512vl,avx512dq,avx512bw")]
unsafe fn run_avx512<K: Kernel>(k: K) -> K::Output {
    k.run::<true>()
}

/// Tests: whether `run_on(isa, ..)` uses fused multiply-adds here.
#[cfg(test)]
pub(crate) fn fused_on(isa: Isa) -> bool {
    isa != Isa::Baseline
        && (isa == Isa::FusedInBaseline || cpu_has(Isa::Avx2Fma) || cfg!(target_feature = "fma"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `a * b + c` accumulated over a run, the way the kernels do it.
    struct Dot<'a>(&'a [f64], &'a [f64]);

    impl Kernel for Dot<'_> {
        type Output = f64;
        const USE_AVX512: bool = true;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> f64 {
            self.0
                .iter()
                .zip(self.1)
                .fold(0.0, |acc, (&a, &b)| crate::tensor::fma::<FMA>(a, b, acc))
        }
    }

    /// Each copy gives exactly its own arithmetic: the AVX2+FMA and AVX-512
    /// copies the bits of `f64::mul_add` (computed here by the library,
    /// outside them), the baseline copy those of a separate multiply and add.
    /// The two differ on this data, so the test sees which copy ran.
    #[test]
    fn each_copy_computes_its_own_arithmetic() {
        let a: Vec<f64> = (0..101)
            .map(|i| (f64::from(i) * 0.731).sin() / 3.0)
            .collect();
        let b: Vec<f64> = (0..101)
            .map(|i| (f64::from(i) * 0.377).cos() * 7.0)
            .collect();
        let fused = run_on(Isa::FusedInBaseline, Dot(&a, &b));
        let by_hand = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |acc, (&x, &y)| x.mul_add(y, acc));
        assert_eq!(fused.to_bits(), by_hand.to_bits());
        let plain = a.iter().zip(&b).fold(0.0f64, |acc, (&x, &y)| x * y + acc);
        assert_ne!(
            fused.to_bits(),
            plain.to_bits(),
            "the data must tell the copies apart"
        );
        assert_eq!(
            run_on(Isa::Baseline, Dot(&a, &b)).to_bits(),
            plain.to_bits()
        );
        for isa in [Isa::Avx2Fma, Isa::Avx512] {
            // without the CPU's support: the best copy below (for AVX2, the baseline)
            let want = if fused_on(isa) { fused } else { plain };
            assert_eq!(
                run_on(isa, Dot(&a, &b)).to_bits(),
                want.to_bits(),
                "{isa:?}"
            );
            if !cpu_has(isa) {
                eprintln!("this CPU has no {}: that copy was not run", isa.name());
            }
        }
        let want = if isa() == Isa::Baseline { plain } else { fused };
        assert_eq!(dispatch(Dot(&a, &b)).to_bits(), want.to_bits());
    }

    /// `BSOLID_SIMD` caps the instruction set (decided once per process, so
    /// `make test-rust` runs the tests again with it).
    #[test]
    fn the_environment_caps_the_instruction_set() {
        let cap = std::env::var("BSOLID_SIMD").unwrap_or_default();
        let best = [Isa::Avx512, Isa::Avx2Fma]
            .into_iter()
            .find(|&i| cpu_has(i))
            .unwrap_or(Isa::Baseline);
        let want = match (cap.as_str(), best) {
            ("baseline", _) => Isa::Baseline,
            ("avx2", Isa::Avx512) => Isa::Avx2Fma,
            _ => best,
        };
        assert_eq!(isa(), want, "BSOLID_SIMD={cap:?}");
    }
}
