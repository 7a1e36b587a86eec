//! The x86-64 SIMD paths and the one place that decides which of them runs.
//!
//! The CPU is detected once (a [`OnceLock`]) into a [`SimdLevel`]; for a level no higher than
//! the detected one, [`tokens`] hands out zero-sized proofs, [`Avx2`] and [`Avx512`], that
//! only the detection can create. The intrinsic lane types ([`avx2::F64x4`],
//! [`avx512::F64x8`]) are constructed only from such a token or inside a function compiled for
//! their instruction set, which is what makes their safe [`crate::lanes::Lane`] methods sound.
//! Every entry into SIMD code takes its token, so the dispatch below is the only place where
//! `unsafe` calls a `#[target_feature]` function from code compiled for the baseline.
//!
//! [`avx2`] is the four-lane code; [`avx512`] the eight-lane code, which uses [`avx2`]'s
//! loads and stores for halves of four (one direction only: [`avx2`] knows nothing of it).

pub(super) mod avx2;
pub(super) mod avx512;

use crate::error::Result;
use crate::quaternion::Layout;

use super::{ConvertOptions, Representation, SimdLevel, convert_items};

pub(crate) use detect::{Avx2, Avx512, Fma, detected, fma, tokens};

/// The detection and its tokens, in a module of their own: the tokens' private fields make
/// them constructible here only.
mod detect {
    use std::sync::OnceLock;

    use super::SimdLevel;

    /// Proof that the CPU has AVX2 and FMA (the exact products of
    /// [`crate::lanes::Lane::two_prod`] on four lanes). Every AVX2 CPU of Intel's and AMD's has
    /// FMA; one without it runs the portable code.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx2(());

    /// Proof that the CPU has AVX2, AVX-512 F and AVX-512 DQ.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx512(());

    impl Avx512 {
        pub(crate) fn avx2(self) -> Avx2 {
            Avx2(())
        }
    }

    /// Proof that the CPU has FMA (the fused multiply-add of [`crate::exact::two_prod`]).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Fma(());

    static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
    static FMA: OnceLock<bool> = OnceLock::new();

    /// The FMA token when this CPU has FMA, detected on the first call. Independent of the
    /// SIMD level: it changes how an exact product is found, never its bits.
    pub(crate) fn fma() -> Option<Fma> {
        FMA.get_or_init(|| std::arch::is_x86_feature_detected!("fma")).then_some(Fma(()))
    }

    /// The highest level this CPU runs, detected on the first call.
    pub(crate) fn detected() -> SimdLevel {
        *LEVEL.get_or_init(|| {
            let avx2 = std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma");
            let avx512 = std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq");
            match (avx2, avx512) {
                (true, true) => SimdLevel::Avx512,
                (true, false) => SimdLevel::Avx2,
                (false, _) => SimdLevel::Portable,
            }
        })
    }

    /// The tokens of `level`, capped at the detected level.
    pub(crate) fn tokens(level: SimdLevel) -> (Option<Avx2>, Option<Avx512>) {
        match level.min(detected()) {
            SimdLevel::Portable => (None, None),
            SimdLevel::Avx2 => (Some(Avx2(())), None),
            SimdLevel::Avx512 => (Some(Avx2(())), Some(Avx512(()))),
        }
    }
}

/// The conversions with a fused path (interleaved data in registers, no SoA buffers).
pub(super) fn has(from: Representation, to: Representation, opts: &ConvertOptions) -> bool {
    use Representation::{Euler, Matrix, Quaternion};
    let pair = matches!(
        (from, to),
        (Matrix, Quaternion(_) | Euler(_)) | (Quaternion(_), Matrix | Quaternion(_) | Euler(_))
    );
    pair && !(from == Matrix && opts.matrix.orthonormalize)
}

/// `convert_block` for a pair [`has`] accepts: the eight-lane loops where `wide` is given and
/// have one, then the four-lane loop for the rest. `stream`: non-temporal stores where a loop
/// has them (decided by the caller for the whole batch, or forced by tests).
#[allow(clippy::too_many_arguments)]
pub(super) fn convert(
    t: Avx2,
    wide: Option<Avx512>,
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
    stream: bool,
) -> Result<()> {
    assert!(has(from, to, opts));
    use Representation::{Euler, Matrix, Quaternion};
    let mut done = 0;
    if let Some(w) = wide {
        // Each callee is compiled for AVX2, AVX-512 F and AVX-512 DQ, and `w` is the Avx512
        // token, which `tokens` hands out only when the detection found all three.
        done = match (from, to) {
            // SAFETY: `w` proves AVX2, AVX-512 F and DQ, the callee's target features.
            (Matrix, Quaternion(layout)) => unsafe {
                avx512::matrix_to_quaternion(w, input, output, layout, base, opts, locks, stream)?
            },
            // SAFETY: `w` proves AVX2, AVX-512 F and DQ, the callee's target features.
            (Quaternion(layout), Matrix) if stream => unsafe {
                avx512::quaternion_to_matrix_streamed(w, input, output, layout, base, opts, locks)?
            },
            // SAFETY: `w` proves AVX2, AVX-512 F and DQ, the callee's target features.
            (Matrix | Quaternion(_), Euler(_)) => unsafe {
                avx512::euler(w, from, to, input, output, base, opts, locks)?
            },
            _ => 0,
        };
    }
    let (wi, wo) = (from.width(), to.width());
    let (input, output) = (&input[done * wi..], &mut output[done * wo..]);
    // SAFETY: the token proves AVX2.
    unsafe { avx2::convert(t, from, to, input, output, base + done, opts, locks) }
}

/// `rotate_block` on four lanes.
#[allow(clippy::too_many_arguments)]
pub(super) fn rotate(
    t: Avx2,
    quaternions: &[f64],
    nq: usize,
    layout: Layout,
    vectors: &[f64],
    nv: usize,
    output: &mut [f64],
    base: usize,
) -> Result<()> {
    // SAFETY: the token proves AVX2.
    unsafe { avx2::rotate(t, quaternions, nq, layout, vectors, nv, output, base) }
}

/// The chunked SoA blocks of `batch` with their kernels on four AVX2 lanes: each is the
/// generic block, compiled here for AVX2 (the blocks and kernels are `inline(always)`).
macro_rules! soa_on_avx2 {
    ($(fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;)*) => {$(
        #[allow(clippy::too_many_arguments)]
        pub(super) fn $name(t: Avx2, $($arg: $ty),*) -> $ret {
            #[target_feature(enable = "avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            fn imp(t: Avx2, $($arg: $ty),*) -> $ret {
                super::$name::<avx2::F64x4>(t, $($arg),*)
            }
            // SAFETY: the token proves AVX2.
            unsafe { imp(t, $($arg),*) }
        }
    )*};
}

soa_on_avx2! {
    fn convert_block(
        from: Representation,
        to: Representation,
        input: &[f64],
        output: &mut [f64],
        base: usize,
        opts: &ConvertOptions,
        locks: &mut Vec<usize>,
    ) -> Result<()>;
    fn compose_block(
        a: &[f64],
        na: usize,
        b: &[f64],
        nb: usize,
        layout: Layout,
        output: &mut [f64],
        base: usize,
    ) -> Result<()>;
}

/// The lanes of `slow` by the scalar code and the other lanes of `lock` into `locks`, in lane
/// order (so that the gimbal-lock indices stay ascending); `first` is the group's first item.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn finish_group(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    (first, lanes, slow, lock): (usize, usize, u32, u32),
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    let lock = lock & !slow;
    if (slow | lock) == 0 {
        return Ok(());
    }
    finish_lanes(from, to, input, output, (first, lanes, slow, lock), base, opts, locks)
}

// Rare (a slow lane or gimbal lock) and large: kept out of the loops that call it, where
// inlined it cost matrix → quaternion a nanosecond per item in L1 (register pressure).
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn finish_lanes(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    (first, lanes, slow, lock): (usize, usize, u32, u32),
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    for l in 0..lanes {
        let i = first + l;
        if slow & (1 << l) != 0 {
            convert_items(from, to, input, output, i..i + 1, base, opts, locks)?;
        } else if lock & (1 << l) != 0 {
            locks.push(base + i);
        }
    }
    Ok(())
}

/// The exact differences of two rotations ([`crate::rotation`]) compiled for FMA, so that each
/// exact product is two instructions instead of Dekker's seventeen; the bits are the same.
pub(crate) mod fused {
    use super::Fma;
    use crate::motion::Frame;
    use crate::quaternion::Quaternion;
    use crate::rotation::{self, Rotation, Vec3};

    pub(crate) fn angle_between(_: Fma, a: Quaternion, b: Quaternion) -> f64 {
        #[target_feature(enable = "fma")]
        fn imp(a: Quaternion, b: Quaternion) -> f64 {
            rotation::angle_between::<true>(a, b)
        }
        // SAFETY: the token proves FMA.
        unsafe { imp(a, b) }
    }

    pub(crate) fn relative_of(_: Fma, a: Quaternion, b: Quaternion, frame: Frame) -> Rotation {
        #[target_feature(enable = "fma")]
        fn imp(a: Quaternion, b: Quaternion, frame: Frame) -> Rotation {
            rotation::relative_of::<true>(a, b, frame)
        }
        // SAFETY: the token proves FMA.
        unsafe { imp(a, b, frame) }
    }

    pub(crate) fn rotation_vector_between(
        _: Fma,
        a: Quaternion,
        b: Quaternion,
        frame: Frame,
        dt: f64,
    ) -> Vec3 {
        #[target_feature(enable = "fma")]
        fn imp(a: Quaternion, b: Quaternion, frame: Frame, dt: f64) -> Vec3 {
            rotation::rotation_vector_between::<true>(a, b, frame, dt)
        }
        // SAFETY: the token proves FMA.
        unsafe { imp(a, b, frame, dt) }
    }

    pub(crate) fn mean_matrix(_: Fma, given: &[Quaternion], w: &[f64]) -> [[(f64, f64); 4]; 4] {
        #[target_feature(enable = "fma")]
        fn imp(given: &[Quaternion], w: &[f64]) -> [[(f64, f64); 4]; 4] {
            crate::stats::mean_matrix_of::<true>(given, w)
        }
        // SAFETY: the token proves FMA.
        unsafe { imp(given, w) }
    }

    pub(crate) fn power_of(_: Fma, q: Quaternion, t: f64) -> Option<Quaternion> {
        #[target_feature(enable = "fma")]
        fn imp(q: Quaternion, t: f64) -> Option<Quaternion> {
            rotation::power_of::<true>(q, t)
        }
        // SAFETY: the token proves FMA.
        unsafe { imp(q, t) }
    }

    pub(crate) fn slerp_of(_: Fma, a: Quaternion, b: Quaternion, t: f64) -> Option<Quaternion> {
        #[target_feature(enable = "fma")]
        fn imp(a: Quaternion, b: Quaternion, t: f64) -> Option<Quaternion> {
            rotation::slerp_of::<true>(a, b, t)
        }
        // SAFETY: the token proves FMA.
        unsafe { imp(a, b, t) }
    }
}
