// The sRGB encoding of a linear value, odd about 0 (as crate::color).
fn encode(v: f32) -> f32 {
    let a = abs(v);
    var e = a * 12.92;
    if (a > 0.0031308) {
        e = 1.055 * pow(a, 1.0 / 2.4) - 0.055;
    }
    return select(e, -e, v < 0.0);
}

// The linear value of an sRGB-encoded one (as crate::color::srgb_to_linear).
fn to_linear(e: f32) -> f32 {
    if (e <= 0.04045) {
        return e / 12.92;
    }
    return pow((e + 0.055) / 1.055, 2.4);
}

// Clamps to [0, 1] and rounds to a code of 0 ..= max (255 or 65535), ties
// away from zero; NaN gives 0 (found from the bits). The fraction test is
// exact where adding 0.5 could round a value just under a tie up.
fn quantise(v: f32, max: f32) -> u32 {
    let is_nan = (bitcast<u32>(v) & 0x7fffffffu) > 0x7f800000u;
    let x = select(clamp(v, 0.0, 1.0), 0.0, is_nan) * max;
    let f = floor(x);
    return u32(f) + select(0u, 1u, x - f >= 0.5);
}
