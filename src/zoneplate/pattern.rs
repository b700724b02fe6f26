//! Sample patterns inside a pixel cell, bit for bit the same as the ones in
//! `shaders/zoneplate.wgsl` (u32 arithmetic only, so both sides agree).
//!
//! A sample is the cell's integer corner plus a fixed-point fraction
//! `m ∈ [0, 2^SUB_BITS)` on each axis. Random positions (jitter, Sobol) are
//! drawn on a 4096-step grid and placed at the middle of their step (m odd),
//! so that quantising them adds no bias; grid positions are exact. Every
//! pattern is deterministic for a given seed and cell.

use super::SUB_BITS;

/// How samples are placed in a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pattern {
    /// n×n regular grid at the stratum centres (spp must be a square).
    Grid,
    /// n×n strata with one uniform random point each (spp must be a square).
    Jitter,
    /// The first spp points of the 2-D Sobol sequence, Owen-scrambled per
    /// cell (hash-based nested uniform scrambling).
    Sobol,
}

/// Errors in a pattern or sample count.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum PatternError {
    /// Unknown name.
    #[error("unknown pattern '{0}' (expected grid, jitter or sobol)")]
    Unknown(String),
    /// spp out of range.
    #[error("spp must be 1 to {MAX_SPP}, got {0}")]
    BadSpp(u64),
    /// grid and jitter need n×n samples.
    #[error("pattern {0} needs a square sample count (1, 4, 9, 16, ...), got spp {1}")]
    NotSquare(&'static str, u32),
}

/// Most samples per pixel.
pub const MAX_SPP: u32 = 65_536;

impl Pattern {
    /// Parses a CLI name.
    pub fn parse(s: &str) -> Result<Pattern, PatternError> {
        match s.to_ascii_lowercase().as_str() {
            "grid" => Ok(Pattern::Grid),
            "jitter" | "stratified" => Ok(Pattern::Jitter),
            "sobol" => Ok(Pattern::Sobol),
            _ => Err(PatternError::Unknown(s.into())),
        }
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::Grid => "grid",
            Pattern::Jitter => "jitter",
            Pattern::Sobol => "sobol",
        }
    }

    /// The shader's `PATTERN` override.
    pub fn shader_code(self) -> crate::shaders::codes::Pattern {
        use crate::shaders::codes::Pattern as Code;
        match self {
            Pattern::Grid => Code::Grid,
            Pattern::Jitter => Code::Jitter,
            Pattern::Sobol => Code::Sobol,
        }
    }

    /// Checks a sample count for this pattern.
    pub fn check_spp(self, spp: u64) -> Result<u32, PatternError> {
        if spp == 0 || spp > u64::from(MAX_SPP) {
            return Err(PatternError::BadSpp(spp));
        }
        let spp = spp as u32;
        if self != Pattern::Sobol && isqrt(spp).pow(2) != spp {
            return Err(PatternError::NotSquare(self.name(), spp));
        }
        Ok(spp)
    }

    /// Fixed-point fractions `(mx, my)` of sample `s` of `spp` in cell
    /// `(cx, cy)`.
    pub fn sample(self, seed: u32, cx: i32, cy: i32, s: u32, spp: u32) -> (u32, u32) {
        let full = 1u32 << SUB_BITS;
        match self {
            Pattern::Grid => {
                let n = isqrt(spp);
                let (a, b) = (s % n, s / n);
                (((2 * a + 1) * full) / (2 * n), ((2 * b + 1) * full) / (2 * n))
            }
            Pattern::Jitter => {
                let n = isqrt(spp);
                let (a, b) = (s % n, s / n);
                let h = cell_hash(seed, cx, cy);
                let u = hash(h ^ (2 * s)) >> 20;
                let v = hash(h ^ (2 * s + 1)) >> 20;
                (2 * ((a * 4096 + u) / n) + 1, 2 * ((b * 4096 + v) / n) + 1)
            }
            Pattern::Sobol => {
                let h = cell_hash(seed, cx, cy);
                let x = owen_scramble(s.reverse_bits(), hash(h ^ 0xa511_e9b3));
                let y = owen_scramble(sobol_dim1(s), hash(h ^ 0x63d8_3595));
                (2 * (x >> 20) + 1, 2 * (y >> 20) + 1)
            }
        }
    }
}

/// Integer square root (floor).
pub fn isqrt(v: u32) -> u32 {
    let mut r = (f64::from(v)).sqrt() as u32;
    while r * r > v {
        r -= 1;
    }
    while (r + 1) * (r + 1) <= v {
        r += 1;
    }
    r
}

/// PCG-based integer hash (Jarzynski and Olano 2020).
pub fn hash(x: u32) -> u32 {
    let state = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// A hash of a seed and a cell (cells may be negative: outside the image).
pub fn cell_hash(seed: u32, cx: i32, cy: i32) -> u32 {
    hash(hash(hash(seed) ^ cx as u32) ^ cy as u32)
}

/// The second Sobol dimension (the Pascal matrix), as a 32-bit fraction.
pub fn sobol_dim1(mut i: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut r = 0;
    while i != 0 {
        if i & 1 != 0 {
            r ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    r
}

/// Hash-based Owen scrambling (Burley 2020, the Laine–Karras permutation
/// applied in bit-reversed order).
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v = v.wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50_b47c);
    v ^= v.wrapping_mul(0xb82f_1e52);
    v ^= v.wrapping_mul(0xc7af_e638);
    v ^= v.wrapping_mul(0x8d22_f6e6);
    v.reverse_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_keeps_one_sample_per_stratum() {
        for s in 0..16 {
            let (mx, my) = Pattern::Jitter.sample(7, -3, 12, s, 16);
            let full = 1 << SUB_BITS;
            assert_eq!(mx * 4 / full, s % 4);
            assert_eq!(my * 4 / full, s / 4);
        }
    }

    #[test]
    fn scrambled_sobol_is_stratified_in_both_axes() {
        // 16 Owen-scrambled Sobol points fill each of 16 columns and rows once.
        let mut cols = [0; 16];
        let mut rows = [0; 16];
        for s in 0..16 {
            let (mx, my) = Pattern::Sobol.sample(3, 5, 9, s, 16);
            cols[(mx >> (SUB_BITS - 4)) as usize] += 1;
            rows[(my >> (SUB_BITS - 4)) as usize] += 1;
        }
        assert_eq!(cols, [1; 16]);
        assert_eq!(rows, [1; 16]);
    }
}
