//! Small numeric kernels on the hot path of the integrator.

/// (sin x, cos x) for the moderate arguments of the forcing term ωt (t is local to one forcing
/// period, so |x| ≲ 2π): Cody–Waite reduction by π/2 and the fdlibm minimax polynomials on
/// [−π/4, π/4]. Absolute error below 4e-16 for |x| ≤ 1e5; larger arguments use the standard
/// library. About twice as fast as `f64::sin_cos`.
// The fdlibm constants are quoted to their published digits.
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 1e5 || !x.is_finite() {
        return x.sin_cos();
    }
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
    const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // π/2 − PIO2_1
    // Round to the nearest quadrant without a libm call (x86-64's baseline has no roundsd).
    let q = x * std::f64::consts::FRAC_2_PI;
    let ki = (q + if q >= 0.0 { 0.5 } else { -0.5 }) as i64;
    let k = ki as f64;
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let z = r * r;
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    match ki.rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// x^a to about 1e-7 relative, for x > 0 (step-size control only needs a few digits):
/// x^a = 2^(a·log₂x) with polynomial log₂ on the mantissa and polynomial 2^f.
#[inline(always)]
pub fn approx_powf(x: f64, a: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return x.powf(a);
    }
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64 - 1023;
    if exp == -1023 {
        return x.powf(a); // subnormal
    }
    // Mantissa m ∈ [1, 2); use u = (m − 1)/(m + 1) and log₂ m = 2/ln2 · atanh(u).
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let u = (m - 1.0) / (m + 1.0);
    let u2 = u * u;
    let atanh = u
        * (1.0
            + u2 * (1.0 / 3.0
                + u2 * (1.0 / 5.0 + u2 * (1.0 / 7.0 + u2 * (1.0 / 9.0 + u2 / 11.0)))));
    let log2x = exp as f64 + 2.0 * std::f64::consts::LOG2_E * atanh;
    let y = a * log2x;
    if !(-1000.0..1000.0).contains(&y) {
        return x.powf(a);
    }
    let mut n = y as i64 as f64; // floor without a libm call
    if n > y {
        n -= 1.0;
    }
    let f = (y - n) * std::f64::consts::LN_2; // 2^(y−n) = e^f, f ∈ [0, ln 2)
    let e = 1.0
        + f * (1.0
            + f * (0.5
                + f * (1.0 / 6.0
                    + f * (1.0 / 24.0
                        + f * (1.0 / 120.0
                            + f * (1.0 / 720.0
                                + f * (1.0 / 5040.0 + f * (1.0 / 40320.0 + f / 362880.0))))))));
    e * f64::from_bits(((n as i64 + 1023) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_std() {
        let mut worst = 0.0f64;
        for i in -200_000..200_000 {
            let x = i as f64 * 1.234_567e-4 * 7.0;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        for x in [0.0, -0.0, 1e-300, 1e5, 2e5, -3e7] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        println!("worst absolute error {worst:e}");
        assert!(worst < 4e-16);
        assert!(sin_cos(f64::NAN).0.is_nan());
    }

    #[test]
    fn approx_powf_is_close() {
        let mut worst = 0.0f64;
        for i in 0..10_000 {
            let x = 10f64.powf(-8.0 + 16.0 * i as f64 / 10_000.0);
            for a in [0.17, 0.04, -0.2, 0.25, 1.0 / 8.0] {
                let (v, v0) = (approx_powf(x, a), x.powf(a));
                worst = worst.max((v - v0).abs() / v0);
            }
        }
        println!("worst relative error {worst:e}");
        assert!(worst < 1e-7);
        assert_eq!(approx_powf(0.0, 0.17), 0.0);
    }
}
