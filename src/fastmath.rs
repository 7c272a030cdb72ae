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

/// x^a to about 1e-5·|a·log₂x| relative, for x > 0: step-size control needs two digits, and this sits on
/// the integrator's critical path (the next step cannot start before its size is known).
/// x^a = 2^(a·log₂x) with log₂ of the mantissa and 2^f by short minimax-like polynomials.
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
    // m ∈ [1, 2): log₂ m ≈ t·p(t), t = m − 1, a least-max-error fit (error < 1.5e-5).
    let t = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000) - 1.0;
    let log2m = t
        * (1.441_964_51
            + t * (-0.709_654_33 + t * (0.417_575_67 + t * (-0.196_251_24 + t * 0.046_379_76))));
    let y = a * (exp as f64 + log2m);
    if !(-1000.0..1000.0).contains(&y) {
        return x.powf(a);
    }
    let mut n = y as i64 as f64; // floor without a libm call
    if n > y {
        n -= 1.0;
    }
    // 2^f for f ∈ [0, 1) (error < 5e-6).
    let f = y - n;
    let e = 1.0 + f * (0.693_018_45 + f * (0.241_445_52 + f * (0.051_951_02 + f * 0.013_580_8)));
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
        assert!(worst < 1e-4);
        assert_eq!(approx_powf(0.0, 0.17), 0.0);
    }
}
