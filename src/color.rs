//! The sRGB transfer function (IEC 61966-2-1), in f64.

/// sRGB-encoded value in [0, 1] to linear light.
pub fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light to sRGB encoding. Values outside [0, 1] are mirrored
/// through the origin and extended, so negative-lobe undershoot survives
/// until the final quantisation clamps it.
pub fn linear_to_srgb(v: f64) -> f64 {
    if v < 0.0 {
        -linear_to_srgb(-v)
    } else if v <= 0.0031308 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A lookup table from an n-bit code to linear light, built in f64.
pub fn decode_lut(levels: usize) -> Vec<f64> {
    let max = (levels - 1) as f64;
    (0..levels).map(|i| srgb_to_linear(i as f64 / max)).collect()
}

/// Quantises a value in code units of `max` (255 or 65535): clamps to
/// [0, max] and rounds to nearest, ties away from zero. NaN becomes 0.
pub fn quantise(v: f64, max: f64) -> u32 {
    let x = (v * max).round();
    if x.is_nan() || x <= 0.0 {
        0
    } else if x >= max {
        max as u32
    } else {
        x as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_round_trips_every_u8_code() {
        for i in 0..=255u32 {
            let v = f64::from(i) / 255.0;
            assert_eq!(quantise(linear_to_srgb(srgb_to_linear(v)), 255.0), i);
        }
    }

    #[test]
    fn quantise_clamps_and_rounds_ties_away() {
        assert_eq!(quantise(-0.2, 255.0), 0);
        assert_eq!(quantise(1.3, 255.0), 255);
        assert_eq!(quantise(0.5 / 255.0, 255.0), 1);
        assert_eq!(quantise(f64::NAN, 255.0), 0);
    }
}
