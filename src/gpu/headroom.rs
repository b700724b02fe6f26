//! Room for f32 values near the top of the range.
//!
//! A pass's partial sums grow to the weights' L1 norm times the data (twice
//! that, plus the reference, under the shaders' `REFERENCE`), so an image
//! within that factor of `f32::MAX` would overflow to infinity on the
//! device where its f64 result is finite. Such an image (found by a scan of
//! its values, which only f32 input needs) is filtered at a power-of-two
//! scale that leaves the room, and the output scaled back, saturating at
//! ±`f32::MAX` where the true result lies past it (a lobe's overshoot next
//! to a value near the limit). A power of two scales exactly but for
//! subnormal values, which lose the bits that fall below 2⁻¹⁴⁹.

use crate::image::Sample;
use crate::plan::Plan;
use crate::weights::WeightTable;

/// The bits of f32 infinity: at or above it (masked of the sign) is not
/// finite.
const EXP: u32 = 0x7f80_0000;

/// A scale of 2⁻ᵏ per channel for the device's input and 2ᵏ for its
/// output. Per channel, because channels filter apart: one near the limit
/// leaves the others' small values (subnormals) as they are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Headroom {
    k: [i32; 4],
}

impl Headroom {
    /// The largest finite magnitude whose sums stay finite in `plan`'s
    /// passes, with a factor 4 to spare for rounding.
    pub fn limit(plan: &Plan) -> f32 {
        let gain = |run: bool, t: &WeightTable| if run { 1.0 + 2.0 * t.largest_l1() } else { 1.0 };
        let g = gain(plan.run_h, &plan.h) * gain(plan.run_v, &plan.v);
        (f64::from(f32::MAX) / (4.0 * g)) as f32
    }

    /// The exponent that brings `largest` under `limit` (0 where it is).
    fn exponent(largest: f32, limit: f32) -> i32 {
        if largest <= limit {
            return 0;
        }
        (f64::from(largest) / f64::from(limit)).log2().ceil().max(1.0) as i32
    }

    /// The scale `plan` needs for RGBA pixels, or `None` where they fit
    /// as they are.
    pub fn for_pixels(plan: &Plan, pixels: &[[f32; 4]]) -> Option<Headroom> {
        let limit = Headroom::limit(plan);
        let k: [i32; 4] = std::array::from_fn(|c| {
            Headroom::exponent(f32::from_bits(largest_finite(pixels.iter().map(|p| p[c].to_bits()))), limit)
        });
        (k != [0; 4]).then_some(Headroom { k })
    }

    /// Whether values whose largest finite magnitude has the bits
    /// `largest` (sign cleared) need a scale in `plan`.
    pub fn exceeds(plan: &Plan, largest: u32) -> bool {
        f32::from_bits(largest) > Headroom::limit(plan)
    }

    /// The exponents k of the channels' scales 2⁻ᵏ.
    pub fn shifts(self) -> [i32; 4] {
        self.k
    }

    /// Scales input pixels down by 2ᵏ.
    pub fn scale_down(self, pixels: &mut [[f32; 4]]) {
        let s = self.k.map(|k| (2.0f64).powi(-k) as f32);
        pixels.iter_mut().for_each(|p| (0..4).for_each(|c| p[c] *= s[c]));
    }

    /// Scales output pixels back up by 2ᵏ, saturating at ±`f32::MAX`: an
    /// infinity here is an overflow of a finite result (non-finite input
    /// comes out as NaN or as if 0, by the policy).
    pub fn scale_up(self, pixels: &mut [[f32; 4]]) {
        let s = self.k.map(|k| (2.0f64).powi(k));
        pixels.iter_mut().for_each(|p| (0..4).for_each(|c| p[c] = f32::from_f64(f64::from(p[c]) * s[c])));
    }
}

/// The bits of the largest finite magnitude among f32 bit patterns (0 for
/// none): an integer maximum of the bits with the sign cleared, which
/// orders them as the values, in a loop without branches.
pub(crate) fn largest_finite(bits: impl Iterator<Item = u32>) -> u32 {
    bits.map(|b| b & !(1 << 31)).map(|b| if b < EXP { b } else { 0 }).fold(0, u32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::Filter;
    use crate::plan::ResizeSpec;

    #[test]
    fn the_largest_finite_magnitude_skips_nan_and_infinity() {
        let v = [1.0f32, -3.0e38, f32::INFINITY, f32::NAN, f32::NEG_INFINITY, 2.0];
        assert_eq!(largest_finite(v.iter().map(|x| x.to_bits())), 3.0e38f32.to_bits());
        assert_eq!(largest_finite([f32::NAN].iter().map(|x| x.to_bits())), 0);
    }

    #[test]
    fn values_near_the_limit_get_a_scale_and_ordinary_ones_none() {
        let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (512, 9), (9, 512))).unwrap();
        let limit = Headroom::limit(&plan);
        assert!(limit > 1e36 && limit < 1e38, "{limit:e}");
        assert_eq!(Headroom::for_pixels(&plan, &[[1.0, -1e30, f32::INFINITY, 0.0]]), None);
        let mut v = [[3.402_823e38f32, -1.0, 1e-45, -3.0e38]];
        let h = Headroom::for_pixels(&plan, &v).expect("a scale");
        assert_eq!(h.shifts()[1..3], [0, 0], "channels that fit keep their scale");
        assert!(3.402_823e38 * (2.0f64).powi(-h.shifts()[0]) <= f64::from(limit));
        h.scale_down(&mut v);
        h.scale_up(&mut v);
        assert_eq!(v, [[3.402_823e38, -1.0, 1e-45, -3.0e38]]);
    }

    #[test]
    fn saturation_keeps_finite_results_finite_and_nan_nan() {
        assert_eq!(f32::from_f64(1e39), f32::MAX);
        assert_eq!(f32::from_f64(-1e39), -f32::MAX);
        assert_eq!(f32::from_f64(f64::INFINITY), f32::INFINITY);
        assert!(f32::from_f64(f64::NAN).is_nan());
        assert_eq!(f32::from_f64(0.5), 0.5);
    }
}
