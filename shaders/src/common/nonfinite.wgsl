// The values of NONFINITE: what a NaN or infinity in the source does.
const NONFINITE_PROPAGATE: u32 = 0u; // an output whose taps saw one is NaN
const NONFINITE_ZERO: u32 = 1u;      // it reads as 0
const NONFINITE_UNNEEDED: u32 = 2u;  // the host checked that none exist

// Channels of v that are NaN or infinite (exponent bits all set), found
// from the bits: a compiler may assume floats are finite.
fn nonfinite(v: vec4<f32>) -> vec4<bool> {
    return (bitcast<vec4<u32>>(v) & vec4<u32>(0x7f800000u)) == vec4<u32>(0x7f800000u);
}

// A quiet NaN in every channel, built at run time: a const-expression that
// evaluates to NaN is a shader-creation error in WGSL.
fn nan4() -> vec4<f32> {
    var bits = 0x7fc00000u;
    return vec4<f32>(bitcast<f32>(bits));
}
