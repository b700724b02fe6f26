// resample_image.wgsl: one separable resampling pass that reads a
// read-only storage texture and writes a storage buffer: nyquist's fast
// host path.
// SPDX-License-Identifier: MIT OR Apache-2.0
// Part of nyquist. CPU twin: src/cpu/resample.rs (same per-pixel loop); the
// 8-bit conversions mirror crate::image_io::{to_working, from_working}.
//
// Why this shape: on llvmpipe (lavapipe) a storage-buffer load or store
// whose address differs across lanes runs lane by lane with a branch per
// 32-bit word, while a storage-image load is one vector gather per texel.
// So everything this pass reads (pixels and weight tables) is an image,
// and its one write per output pixel goes to a buffer (cheaper there than
// an image store). The host copies an intermediate buffer into an image
// for the second pass.
//
// Entry points (one invocation per output pixel; dispatch
// (ceil(dst_width / 64), rows, 1)):
//   entry pass_h @workgroup_size(64, 1, 1)
//     out(x, y) = sum_t w[x][t] * src(map(first_x + t), row0 + y)
//   entry pass_v @workgroup_size(64, 1, 1)
//     out(x, y) = sum_t w[row0 + y][t] * src(x, map(first_(row0 + y) + t))
//   out(x, y) is written at dst index y * dst_stride + x (of the bound window).
//
// Bindings (all group 0):
//   @group(0) @binding(0) var<uniform> params: Params
//   @group(0) @binding(1) var table: texture_storage_2d<rgba32uint, read>
//     row r is output r's taps: texel (0, r) = (first as i32 bits, count, 0, 0),
//     texels (1 + q, r) = weights 4q .. 4q + 3 as f32 bits (zero past count)
//   @group(0) @binding(2) var src_f32: texture_storage_2d<rgba32float, read>
//     read when SRC_U8 is false: linear, premultiplied working values
//   @group(0) @binding(3) var src_u8: texture_storage_2d<rgba8unorm, read>
//     read when SRC_U8 is true: stored 8-bit values, straight alpha
//   @group(0) @binding(4) var lut: texture_storage_2d<r32float, read>
//     256 x 1: the linear value of each 8-bit sRGB code (read when DECODE)
//   @group(0) @binding(5) var<storage, read_write> dst_f32: array<vec4<f32>>
//     written when DST_U8 is false
//   @group(0) @binding(6) var<storage, read_write> dst_u8: array<u32>
//     written when DST_U8 is true: RGBA8 packed little-endian (R lowest)
//   Bindings a variant does not read or write still need a resource bound.
//
// Overrides:
//   override EDGE: u32 = 0u   range 0..=3: 0 = indices are in range, 1 clamp,
//     2 reflect (half-sample symmetric), 3 wrap
//   override NONFINITE: u32 = 0u   range 0..=2: 0 propagate (an output channel
//     whose f32 sum is not finite, as a NaN or infinite tap makes it, is NaN),
//     1 such values read as 0, 2 the host checked that none exist
//   override SRC_U8: bool = false   range false..=true: read src_u8 (and convert
//     to working values) instead of src_f32
//   override DST_U8: bool = false   range false..=true: write dst_u8 (convert
//     back to stored 8-bit values) instead of dst_f32
//   override DECODE: bool = false   range false..=true: 8-bit colour is sRGB:
//     decode it through lut on load and encode it on store (alpha stays linear)
//   override PREMULTIPLY: bool = false   range false..=true: multiply 8-bit
//     colour by alpha on load, and divide on store (alpha < 0.5/255 gives 0)
//
// struct Params (uniform, 16 bytes):
//   offset 0 dst_width: u32    output pixels per row
//   offset 4 rows: u32         output rows in this dispatch
//   offset 8 row0: u32         first output row of this dispatch
//   offset 12 dst_stride: u32  pixels between output rows in dst
//
// Accuracy: as resample.wgsl (f32 sums, f32 weights). 8-bit stores clamp
// to [0, 1] and round to nearest, ties away from zero; NaN stores 0.

struct Params {
    dst_width: u32,
    rows: u32,
    row0: u32,
    dst_stride: u32,
}

override EDGE: u32 = 0u;
override NONFINITE: u32 = 0u;
override SRC_U8: bool = false;
override DST_U8: bool = false;
override DECODE: bool = false;
override PREMULTIPLY: bool = false;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var table: texture_storage_2d<rgba32uint, read>;
@group(0) @binding(2) var src_f32: texture_storage_2d<rgba32float, read>;
@group(0) @binding(3) var src_u8: texture_storage_2d<rgba8unorm, read>;
@group(0) @binding(4) var lut: texture_storage_2d<r32float, read>;
@group(0) @binding(5) var<storage, read_write> dst_f32: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> dst_u8: array<u32>;

// Channels of v that are NaN or infinite (exponent bits all set).
fn nonfinite(v: vec4<f32>) -> vec4<bool> {
    return (bitcast<vec4<u32>>(v) & vec4<u32>(0x7f800000u)) == vec4<u32>(0x7f800000u);
}

// A value as a tap reads it: under NONFINITE 1, NaN and infinity read as 0.
fn screen(v: vec4<f32>) -> vec4<f32> {
    if (NONFINITE == 1u) {
        return select(v, vec4<f32>(0.0), nonfinite(v));
    }
    return v;
}

// The output value. Under NONFINITE 0 a channel whose sum is not finite
// is NaN: a NaN or infinite tap makes the f32 sum NaN or infinite (0 times
// infinity included), and the bit test cannot be folded away by a compiler
// that assumes finite floats. (A finite sum that overflows f32 is NaN too.)
fn finish(acc: vec4<f32>) -> vec4<f32> {
    if (NONFINITE == 0u) {
        return select(acc, vec4<f32>(bitcast<f32>(0x7fc00000u)), nonfinite(acc));
    }
    return acc;
}

// Maps a tap index to the index it reads on an axis of length n, as
// EdgeMode::map does on the CPU.
fn map_edge(j: i32, n: i32) -> i32 {
    if (EDGE == 1u) {
        return clamp(j, 0, n - 1);
    } else if (EDGE == 2u) {
        let p = 2 * n;
        var m = j % p;
        if (m < 0) { m = m + p; }
        if (m >= n) { m = p - 1 - m; }
        return m;
    } else if (EDGE == 3u) {
        var m = j % n;
        if (m < 0) { m = m + n; }
        return m;
    }
    return j;
}

fn decode(c: f32) -> f32 {
    return textureLoad(lut, vec2<i32>(i32(round(c * 255.0)), 0)).x;
}

// The working value at (x, y): linear and premultiplied.
fn load(x: i32, y: i32) -> vec4<f32> {
    if (SRC_U8) {
        var p = textureLoad(src_u8, vec2<i32>(x, y));
        if (DECODE) {
            p = vec4<f32>(decode(p.r), decode(p.g), decode(p.b), p.a);
        }
        if (PREMULTIPLY) {
            p = vec4<f32>(p.rgb * p.a, p.a);
        }
        return p;
    }
    return textureLoad(src_f32, vec2<i32>(x, y));
}

fn encode(v: f32) -> f32 {
    let a = abs(v);
    var e = a * 12.92;
    if (a > 0.0031308) {
        e = 1.055 * pow(a, 1.0 / 2.4) - 0.055;
    }
    return select(e, -e, v < 0.0);
}

// Clamps to [0, 1] and rounds to a code, ties away from zero; NaN gives 0.
fn quantise(v: f32) -> u32 {
    let c = select(clamp(v, 0.0, 1.0), 0.0, v != v);
    return u32(floor(c * 255.0 + 0.5));
}

fn store(i: u32, v: vec4<f32>) {
    if (DST_U8) {
        var c = v;
        if (PREMULTIPLY) {
            if (c.a < 0.5 / 255.0) {
                c = vec4<f32>(0.0, 0.0, 0.0, c.a);
            } else {
                c = vec4<f32>(c.rgb / c.a, c.a);
            }
        }
        if (DECODE) {
            c = vec4<f32>(encode(c.r), encode(c.g), encode(c.b), c.a);
        }
        dst_u8[i] = quantise(c.r) | (quantise(c.g) << 8u) | (quantise(c.b) << 16u) | (quantise(c.a) << 24u);
    } else {
        dst_f32[i] = v;
    }
}

fn src_size() -> vec2<i32> {
    if (SRC_U8) {
        return vec2<i32>(textureDimensions(src_u8));
    }
    return vec2<i32>(textureDimensions(src_f32));
}

// Tap j of a row: the pixel at mapped index j along the filtered axis.
fn fetch(j: i32, len: i32, fixed: i32, vertical: bool) -> vec4<f32> {
    let m = map_edge(j, len);
    if (vertical) {
        return screen(load(fixed, m));
    }
    return screen(load(m, fixed));
}

// The filtered value along one axis: taps of table row `r`, reading
// (fixed, j) for vertical passes and (j, fixed) for horizontal ones, four
// taps per table texel. Taps past the row's count have weight 0 and read
// the row's last pixel again: that pixel is read anyway, so a NaN or
// infinity there changes nothing that the real tap does not.
fn filter_axis(r: u32, fixed: i32, vertical: bool) -> vec4<f32> {
    let hdr = textureLoad(table, vec2<u32>(0u, r));
    let first = bitcast<i32>(hdr.x);
    let last = first + i32(hdr.y) - 1;
    let size = src_size();
    let len = select(size.x, size.y, vertical);
    var acc = vec4<f32>(0.0);
    for (var q = 0u; 4u * q < hdr.y; q = q + 1u) {
        let w = bitcast<vec4<f32>>(textureLoad(table, vec2<u32>(q + 1u, r)));
        let j = first + i32(4u * q);
        acc = acc + w.x * fetch(j, len, fixed, vertical);
        acc = acc + w.y * fetch(min(j + 1, last), len, fixed, vertical);
        acc = acc + w.z * fetch(min(j + 2, last), len, fixed, vertical);
        acc = acc + w.w * fetch(min(j + 3, last), len, fixed, vertical);
    }
    return finish(acc);
}

@compute @workgroup_size(64, 1, 1)
fn pass_h(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.rows) {
        return;
    }
    store(gid.y * params.dst_stride + gid.x, filter_axis(gid.x, i32(params.row0 + gid.y), false));
}

@compute @workgroup_size(64, 1, 1)
fn pass_v(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.rows) {
        return;
    }
    store(gid.y * params.dst_stride + gid.x, filter_axis(params.row0 + gid.y, i32(gid.x), true));
}
