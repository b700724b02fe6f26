// resample_texture.wgsl: separable resampling from a texture into a storage
// texture, for engines that hold images as textures.
// SPDX-License-Identifier: MIT OR Apache-2.0
// Generated from shaders/src/resample_texture.wgsl by `make shaders`: edit that file, not this one.
// Part of nyquist. CPU twin: src/cpu/resample.rs (same per-pixel loop; the
// horizontal pass here also applies the vertical edge mapping, so that the
// intermediate band holds exactly the rows the vertical taps read).
//
// Work is done in bands of output rows [row0, row0 + rows). For a band, the
// vertical taps read source rows v0 .. v0 + mid_rows (before edge mapping).
// 1. horizontal fills mid (mid_rows x dst_width) with the horizontal pass over
//    source rows map_v(v0 + r), r = 0 .. mid_rows;
// 2. vertical_<format> writes dst rows row0 .. row0 + rows from mid.
//
// Entry points (one invocation per output pixel, but horizontal4):
//   entry horizontal @workgroup_size(64, 1, 1)
//     dispatch (ceil(dst_width / 64), mid_rows, 1)
//   entry horizontal4 @workgroup_size(64, 1, 1)
//     the horizontal pass four outputs at a time (a block: outputs 4i .. 4i + 3),
//     over their common span of taps; taps_h holds one row per block and
//     block_weights_h a vec4 (one weight per output, 0 outside its taps) per
//     tap; dispatch (ceil(ceil(dst_width / 4) / 64), mid_rows, 1)
//   entry vertical_rgba8unorm @workgroup_size(64, 1, 1)
//     dispatch (ceil(dst_width / 64), rows, 1); writes dst_rgba8unorm
//   entry vertical_rgba16float @workgroup_size(64, 1, 1)
//     dispatch (ceil(dst_width / 64), rows, 1); writes dst_rgba16float
//   entry vertical_rgba32float @workgroup_size(64, 1, 1)
//     dispatch (ceil(dst_width / 64), rows, 1); writes dst_rgba32float
//
// Bindings (all group 0; each entry point uses only its own subset):
//   @group(0) @binding(0) var<uniform> params: Params
//   @group(0) @binding(1) var<storage, read> taps_h: array<vec4<u32>>
//   @group(0) @binding(2) var<storage, read> weights_h: array<f32>
//   @group(0) @binding(3) var<storage, read> taps_v: array<vec4<u32>>
//   @group(0) @binding(4) var<storage, read> weights_v: array<f32>
//   @group(0) @binding(5) var src: texture_2d<f32>
//     read with textureLoad, level 0; an -srgb format returns linear values
//   @group(0) @binding(6) var<storage, read_write> mid: array<vec4<f32>>
//   @group(0) @binding(7) var dst_rgba8unorm: texture_storage_2d<rgba8unorm, write>
//   @group(0) @binding(8) var dst_rgba16float: texture_storage_2d<rgba16float, write>
//   @group(0) @binding(9) var dst_rgba32float: texture_storage_2d<rgba32float, write>
//   @group(0) @binding(10) var<storage, read> block_weights_h: array<vec4<f32>>
//   horizontal uses 0, 1, 2, 5, 6; horizontal4 uses 0, 1, 5, 6, 10;
//   vertical_<format> uses 0, 3, 4, 6 and its dst.
//
// Overrides:
//   override EDGE: u32 = 0u          range 0..=3: 0 renormalise or zero (the
//     tables keep indices in range), 1 clamp, 2 reflect, 3 wrap
//   override PREMULTIPLY: bool = false   range false..=true: multiply colour
//     by alpha on load and divide after filtering (alpha < 0.5/255 gives 0)
//   override ENCODE: bool = false   range false..=true: encode colour to sRGB
//     after filtering (linear-light work stored as sRGB codes in an rgba8unorm
//     texture, which cannot be an -srgb storage texture)
//   override REFERENCE: bool = false   range false..=true: sum each row as
//     differences from its middle tap (common/reference.wgsl), so that a
//     flat region comes back exactly; only where every row's weights sum
//     to 1, i.e. not with zero edges
//
// struct Params (uniform, 32 bytes):
//   offset 0 src_width: u32   source texture size
//   offset 4 src_height: u32
//   offset 8 dst_width: u32   destination texture size
//   offset 12 dst_height: u32
//   offset 16 row0: u32       first destination row of this band
//   offset 20 rows: u32       destination rows in this band
//   offset 24 v0: i32         first (unmapped) source row held in mid
//   offset 28 mid_rows: u32   rows held in mid
//
// Tables: as in resample.wgsl (vec4<u32> rows: first index as i32 bits,
// count, weight offset, 0; f32 weights), one row per destination column
// (taps_h) and per destination row (taps_v), indexed by absolute position.
// For horizontal4, a row per block: the first input index of the block's
// span (i32 bits), the span's tap count, the index of its first vec4 in
// block_weights_h, and the input index (i32 bits, before edge mapping) of
// a pixel every output of the block reads: its reference under REFERENCE.

struct Params {
    src_width: u32,
    src_height: u32,
    dst_width: u32,
    dst_height: u32,
    row0: u32,
    rows: u32,
    v0: i32,
    mid_rows: u32,
}

override EDGE: u32 = 0u;
override PREMULTIPLY: bool = false;
override ENCODE: bool = false;
override REFERENCE: bool = false;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> taps_h: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read> weights_h: array<f32>;
@group(0) @binding(3) var<storage, read> taps_v: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> weights_v: array<f32>;
@group(0) @binding(5) var src: texture_2d<f32>;
@group(0) @binding(6) var<storage, read_write> mid: array<vec4<f32>>;
@group(0) @binding(7) var dst_rgba8unorm: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(8) var dst_rgba16float: texture_storage_2d<rgba16float, write>;
@group(0) @binding(9) var dst_rgba32float: texture_storage_2d<rgba32float, write>;
@group(0) @binding(10) var<storage, read> block_weights_h: array<vec4<f32>>;

// The values of EDGE: how a tap index outside the axis is mapped.
const EDGE_IN_RANGE: u32 = 0u; // no mapping: the host's taps are in range
const EDGE_CLAMP: u32 = 1u;
const EDGE_REFLECT: u32 = 2u;  // half-sample symmetric
const EDGE_WRAP: u32 = 3u;

// Maps a tap index to the index it reads on an axis of length n, as
// EdgeMode::map does on the CPU.
fn map_edge(j: i32, n: i32) -> i32 {
    if (EDGE == EDGE_CLAMP) {
        return clamp(j, 0, n - 1);
    } else if (EDGE == EDGE_REFLECT) {
        let p = 2 * n;
        var m = j % p;
        if (m < 0) { m = m + p; }
        if (m >= n) { m = p - 1 - m; }
        return m;
    } else if (EDGE == EDGE_WRAP) {
        var m = j % n;
        if (m < 0) { m = m + n; }
        return m;
    }
    return j;
}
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
// Sums of taps under REFERENCE: each tap adds w * (x - r) for a reference
// value r read among the output's own taps (its middle one), and the
// output is r plus the sum. That is exact on a flat region (every
// difference is 0), keeps the partial sums at the scale of the data's
// local variation, and needs every row's weights to sum to 1, so the host
// turns it off (r = 0: a plain sum) for zero edges and windows that cut a
// row. A reference outside the taps would make an outlier there cost
// accuracy to outputs that never read it.
// A non-finite r reads as 0: the channel that saw it is a non-finite
// tap's anyway, whatever the policy makes of it.
fn reference(v: vec4<f32>) -> vec4<f32> {
    if (!REFERENCE) {
        return vec4<f32>(0.0);
    }
    return select(v, vec4<f32>(0.0), nonfinite(v));
}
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

fn load(x: i32, y: i32) -> vec4<f32> {
    let p = textureLoad(src, vec2<i32>(x, y), 0);
    if (PREMULTIPLY) {
        return vec4<f32>(p.rgb * p.a, p.a);
    }
    return p;
}

@compute @workgroup_size(64, 1, 1)
fn horizontal(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.mid_rows) {
        return;
    }
    let y = map_edge(params.v0 + i32(gid.y), i32(params.src_height));
    let row = taps_h[gid.x];
    let first = bitcast<i32>(row.x);
    let r = reference(load(map_edge(first + i32(row.y / 2u), i32(params.src_width)), y));
    var acc = vec4<f32>(0.0);
    for (var t = 0u; t < row.y; t = t + 1u) {
        let x = map_edge(first + i32(t), i32(params.src_width));
        acc = acc + weights_h[row.z + t] * (load(x, y) - r);
    }
    mid[gid.y * params.dst_width + gid.x] = r + acc;
}

@compute @workgroup_size(64, 1, 1)
fn horizontal4(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i0 = 4u * gid.x;
    if (i0 >= params.dst_width || gid.y >= params.mid_rows) {
        return;
    }
    let y = map_edge(params.v0 + i32(gid.y), i32(params.src_height));
    let blk = taps_h[gid.x];
    let first = bitcast<i32>(blk.x);
    let r = reference(load(map_edge(bitcast<i32>(blk.w), i32(params.src_width)), y));
    var a0 = vec4<f32>(0.0);
    var a1 = vec4<f32>(0.0);
    var a2 = vec4<f32>(0.0);
    var a3 = vec4<f32>(0.0);
    for (var t = 0u; t < blk.y; t = t + 1u) {
        let w = block_weights_h[blk.z + t];
        let p = load(map_edge(first + i32(t), i32(params.src_width)), y) - r;
        a0 = a0 + w.x * p;
        a1 = a1 + w.y * p;
        a2 = a2 + w.z * p;
        a3 = a3 + w.w * p;
    }
    let o = gid.y * params.dst_width + i0;
    mid[o] = r + a0;
    if (i0 + 1u < params.dst_width) {
        mid[o + 1u] = r + a1;
    }
    if (i0 + 2u < params.dst_width) {
        mid[o + 2u] = r + a2;
    }
    if (i0 + 3u < params.dst_width) {
        mid[o + 3u] = r + a3;
    }
}

fn vertical_value(gid: vec3<u32>) -> vec4<f32> {
    let row = taps_v[gid.y + params.row0];
    let first = bitcast<i32>(row.x);
    let r = reference(mid[u32(first + i32(row.y / 2u) - params.v0) * params.dst_width + gid.x]);
    var sum = vec4<f32>(0.0);
    for (var t = 0u; t < row.y; t = t + 1u) {
        let m = u32(first + i32(t) - params.v0);
        sum = sum + weights_v[row.z + t] * (mid[m * params.dst_width + gid.x] - r);
    }
    var acc = r + sum;
    if (PREMULTIPLY) {
        if (acc.a < 0.5 / 255.0) {
            acc = vec4<f32>(0.0, 0.0, 0.0, acc.a);
        } else {
            acc = vec4<f32>(acc.rgb / acc.a, acc.a);
        }
    }
    if (ENCODE) {
        return vec4<f32>(encode(acc.r), encode(acc.g), encode(acc.b), acc.a);
    }
    return acc;
}

@compute @workgroup_size(64, 1, 1)
fn vertical_rgba8unorm(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.rows) {
        return;
    }
    textureStore(dst_rgba8unorm, vec2<u32>(gid.x, gid.y + params.row0), vertical_value(gid));
}

@compute @workgroup_size(64, 1, 1)
fn vertical_rgba16float(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.rows) {
        return;
    }
    textureStore(dst_rgba16float, vec2<u32>(gid.x, gid.y + params.row0), vertical_value(gid));
}

@compute @workgroup_size(64, 1, 1)
fn vertical_rgba32float(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.rows) {
        return;
    }
    textureStore(dst_rgba32float, vec2<u32>(gid.x, gid.y + params.row0), vertical_value(gid));
}
