//! Exact scaling by powers of two, the one definition every module uses.
//!
//! Every routine that squares or multiplies components first brings the largest one into
//! [1, 2) by a power of two, an exact operation, so that inputs from 1e-300 to 1e300 neither
//! overflow nor underflow in intermediate steps, and only a result that truly is not
//! representable is refused. The powers are built from exponent bits rather than by `powi`,
//! so the scalar code and the lanes of [`crate::lanes::Lane::pow2_neg_exponent`] (which does
//! the same bit arithmetic per lane) agree to the bit.

/// 2^1023: a finite m has floor(log2 m) ≤ 1022 iff m < 2^1023, the range where 2^-e is normal.
pub(crate) const P1023: f64 = f64::from_bits(2046 << 52);

/// 2^1001 and 2^-1000: a normal m has floor(log2 m) in [-1000, 1000] iff 2^-1000 ≤ m < 2^1001,
/// the range where [`ldexp`] takes a single step.
/// 2^20: below it an angle's rounding error (≤ 2^-33) is small enough that its square is far
/// under an ulp, so it can be carried as a first-order correction to cos and sin.
pub(crate) const P20: f64 = f64::from_bits((1023 + 20) << 52);
pub(crate) const P1001: f64 = f64::from_bits(2024 << 52);
pub(crate) const PM1000: f64 = f64::from_bits(23 << 52);

/// 2^e for e in the normal exponent range [-1022, 1023], built from its bits (exact).
#[inline(always)]
#[must_use]
pub(crate) fn pow2(e: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&e));
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// 2^-e with e = floor(log2 m), for a normal m < 2^1023 (from the exponent bits).
#[inline(always)]
#[must_use]
pub(crate) fn pow2_neg_exponent(m: f64) -> f64 {
    let biased = (m.to_bits() >> 52) & 0x7ff;
    f64::from_bits((2046 - biased) << 52)
}

/// 2^e with e = floor(log2 m), for a normal m: m's exponent bits alone.
#[inline(always)]
#[must_use]
pub(crate) fn pow2_exponent(m: f64) -> f64 {
    f64::from_bits(m.to_bits() & f64::INFINITY.to_bits())
}

/// x · 2^e, in steps that each stay within the normal range of a power of two. The steps move
/// monotonically from x to the result, so an intermediate can only underflow if the result does.
#[must_use]
pub(crate) fn ldexp(mut x: f64, mut e: i32) -> f64 {
    while e > 1000 {
        x *= pow2(1000);
        e -= 1000;
    }
    while e < -1000 {
        x *= pow2(-1000);
        e += 1000;
    }
    x * pow2(e)
}

/// floor(log2 m) for a finite m > 0, subnormals included.
#[must_use]
pub(crate) fn exponent(m: f64) -> i32 {
    debug_assert!(m.is_finite() && m > 0.0);
    if m < f64::MIN_POSITIVE {
        exponent(m * pow2(64)) - 64
    } else {
        ((m.to_bits() >> 52) & 0x7ff) as i32 - 1023
    }
}

/// A power of two 2^k such that m·2^k lies in [1, 2), for a finite m ≥ `f64::MIN_POSITIVE`:
/// multiplying by it is exact, and squares of the scaled components can neither overflow nor
/// underflow.
#[must_use]
pub(crate) fn pow2_scale(m: f64) -> f64 {
    debug_assert!(m.is_finite() && m >= f64::MIN_POSITIVE);
    if m < P1023 {
        return pow2_neg_exponent(m);
    }
    // 2^-1023 is subnormal: two normal factors instead.
    pow2(-512) * pow2(-511)
}

/// A power of two to scale by before squaring: for a normal m > 0, [`pow2_scale`]; for a
/// subnormal m, 2^1000, which brings m·2^k into [2^-74, 2^-22], far from both underflow of its
/// square and overflow; 1 for m = 0 or a non-finite m. Multiplying by it is exact unless the
/// product underflows.
#[must_use]
pub(crate) fn scale_for(m: f64) -> f64 {
    if m == 0.0 || !m.is_finite() {
        1.0
    } else if m < f64::MIN_POSITIVE {
        pow2(1000)
    } else {
        pow2_scale(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_are_exact_and_scaled_into_one_two() {
        for m in [f64::MIN_POSITIVE, 1e-300, 0.75, 1.0, 3.0, 1e300, P1023 * 0.999, P1023, f64::MAX]
        {
            let s = scale_for(m);
            assert!((1.0..2.0).contains(&(m * s)), "{m:e} · {s:e}");
            // a power of two: no mantissa bits, or (2^-1023, subnormal) a single one
            let (bits, mantissa) = (s.to_bits(), (1 << 52) - 1);
            assert!(bits & mantissa == 0 || bits.is_power_of_two(), "{s:e}");
        }
        assert_eq!(pow2_neg_exponent(6.0), 0.25);
        assert_eq!(pow2_exponent(6.0), 4.0);
        // The sign is not part of the exponent: callers pass a magnitude.
        assert_eq!(pow2_exponent(-0.3), 0.25);
        assert_eq!(scale_for(5e-324), 2f64.powi(1000));
        // 2^-1075 is half the smallest subnormal: a tie, rounded to even (zero); 1.5·2^-1075 is
        // three quarters of it and rounds up to it.
        assert_eq!(ldexp(1.0, -1074 - 1), 0.0);
        assert_eq!(ldexp(1.5, -1074 - 1), 5e-324);
        assert_eq!(ldexp(1.0, -1074), 5e-324);
        assert_eq!(exponent(5e-324), -1074);
        assert_eq!((P1001, PM1000), (2f64.powi(1001), 2f64.powi(-1000)));
    }
}
