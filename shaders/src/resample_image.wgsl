// resample_image.wgsl: one separable resampling pass (or both, fused) that
// reads a read-only storage texture (or the previous pass's buffer) and
// writes a storage buffer: nyquist's fast host path.
// SPDX-License-Identifier: MIT OR Apache-2.0
// #generated
// Part of nyquist. CPU twins: src/cpu/resample.rs (same per-pixel loop)
// and src/cpu/fused.rs (pass_hv's loop); the stored-value conversions
// mirror crate::image_io::{to_working, from_working}.
//
// Why this shape: on llvmpipe (lavapipe) a storage-buffer load or store
// whose address differs across lanes runs lane by lane, while a
// storage-image load is one vector gather per texel. So the weight tables
// are images, a source texture is a storage image, and the outputs go to
// a buffer (cheaper there than an image store). A pass whose input is
// already a buffer (the previous pass's result, or an f32 upload on a CPU
// adapter) reads it in place (SRC_BUF) where that costs less than a copy
// into an image. Where a job allows it, pass_hv runs both axes at once
// and keeps the intermediate in registers: no store and reload of it.
// Measurements: docs/performance.md.
//
// Entry points (pass_h and pass_v: one invocation per output pixel, dispatch
// (ceil(dst_width / 64), rows, 1); the others as given):
//   entry pass_h @workgroup_size(64, 1, 1)
//     out(x, y) = sum_t w[x][t] * src(map(first_x + t), row0 + y)
//   entry pass_v @workgroup_size(64, 1, 1)
//     out(x, y) = sum_t w[row0 + y][t] * src(x, map(first_(row0 + y) + t))
//   entry pass_h4 @workgroup_size(64, 1, 1)
//     block kernel: invocation (b, g) writes outputs x = 4b .. 4b + 3 of rows
//     g * REPEAT .. g * REPEAT + REPEAT - 1; dispatch
//     (ceil(ceil(dst_width / 4) / 64), ceil(rows / REPEAT), 1)
//   entry pass_v4 @workgroup_size(64, 1, 1)
//     block kernel: invocation (g, b) writes output rows row0 + 4b .. + 3 of
//     columns g * REPEAT .. g * REPEAT + REPEAT - 1; dispatch
//     (ceil(ceil(dst_width / REPEAT) / 64), ceil(rows / 4), 1); row0 is a
//     multiple of 4
//   entry pass_pack @workgroup_size(64, 1, 1)
//     invocation (b, y) converts outputs x = 4b .. 4b + 3 of row row0 + y,
//     read from src_buf (working values, as SRC_BUF reads them), to stored
//     values in dst_raw; dispatch (ceil(ceil(dst_width / 4) / 64), rows, 1).
//     It follows a last pass whose kernel stores single pixels (pass_h,
//     pass_v, pass_v4), where stored samples narrower than a word could
//     not be written apart.
//   entry pass_hv @workgroup_size(64, 1, 1)
//     fused kernel, both axes: invocation (b, g) writes outputs x = 4b ..
//     4b + 3 of the rows of segment row0 / SEGMENT + g (schedule texel
//     (0, segment)); dispatch (ceil(ceil(dst_width / 4) / 64),
//     ceil(rows / SEGMENT), 1); row0 is a multiple of SEGMENT. Each step
//     of the segment filters one source row horizontally as pass_h4 does
//     (table = the horizontal block table), adds it into the SLOTS outputs
//     in flight with the schedule's weights, then writes the `finish`
//     oldest and shifts the others down: no intermediate image (layout and
//     why: src/fused.rs). Every invocation of a workgroup runs its
//     segment's steps, those past the row's end storing nothing, so that
//     under ROW_SYNC a barrier can open each step.
//     limit maxStorageTexturesPerShaderStage >= 5: it binds the schedule
//     as a fifth storage texture, one past WebGPU's default of 4. A host on
//     a device with fewer runs pass_h4 then pass_v4 instead (nyquist's host
//     code leaves binding 8 out of the layout there).
//   out(x, y) is written at dst index y * dst_stride + x (of the bound window).
//   The block kernels read the BLOCK_SPAN pixels that four neighbouring
//   outputs share once, with the block's weights held in registers (on a
//   2x downscale, 3.5 loads per output instead of 11 for mitchell). Each
//   output multiply-adds only the pixels of its reach (REACH_LO, REACH_HI:
//   those some block gives it a nonzero weight). The block kernels and
//   pass_hv run only under NONFINITE 2 (a pixel weighted 0 for one output
//   of the block is still read for it).
//
// Bindings (all group 0):
//   @group(0) @binding(0) var<uniform> params: Params
//   @group(0) @binding(1) var table: texture_storage_2d<rgba32uint, read>
//     row r is output r's taps: texel (0, r) = (first as i32 bits, count, 0, 0),
//     texels (1 + q, r) = weights 4q .. 4q + 3 as f32 bits (zero past count);
//     for pass_h4 / pass_v4, row b is block b (outputs 4b .. 4b + 3):
//     texel (0, b) = (base as i32 bits, span, reference, 0) where reference
//     is the block pixel every output reads (the REFERENCE pixel; the host
//     runs per-output kernels where a block has none), texel (1 + i, b) = the
//     four outputs' weights for pixel base + i, i < span (zero where a pixel
//     is outside an output's taps)
//   @group(0) @binding(2) var src_f32: texture_storage_2d<rgba32float, read>
//     read when SRC_CHANNELS is 0 and SRC_BUF false: linear, premultiplied
//     working values
//   @group(0) @binding(3) var src_raw: texture_storage_2d<rgba32uint, read>
//     read when SRC_CHANNELS > 0: the stored image's bytes as they are,
//     row y in texel row y (params.src_width pixels of SRC_CHANNELS
//     samples of SRC_BYTES bytes, little-endian, padded to whole texels);
//     straight alpha
//   @group(0) @binding(4) var lut: texture_storage_2d<r32float, read>
//     256 x 257: row 0 holds the linear value of each 8-bit sRGB code,
//     rows 1 .. 256 those of the 16-bit codes (code c at (c % 256,
//     1 + c / 256)); read when DECODE
//   @group(0) @binding(5) var<storage, read_write> dst_f32: array<vec4<f32>>
//     written when DST_CHANNELS is 0
//   @group(0) @binding(6) var<storage, read_write> dst_raw: array<vec4<u32>>
//     written when DST_CHANNELS > 0: stored samples packed little-endian as
//     the source's (output i's first byte at i * DST_CHANNELS * DST_BYTES),
//     byte k of the binding in word k / 4 % 4 of element k / 16; only
//     pass_h4, pass_hv and pass_pack write it, four outputs at a time,
//     so dst_stride must be a multiple of 4 (the row's padding receives
//     the outputs past dst_width)
//   @group(0) @binding(7) var<storage, read> src_buf: array<vec4<f32>>
//     read instead of src_f32 when SRC_BUF is true: a window of the source's
//     rows, source row src_row0 + i at index i * src_stride (working values)
//   @group(0) @binding(8) var schedule: texture_storage_2d<rgba32uint, read>
//     read by pass_hv: texel (0, s) = segment s's (first step's texel row,
//     steps, first output row, output rows); step texel row i: texel (0, i)
//     = (source row, outputs finished after it, entries, 0) where entries
//     (under REFERENCE) has bit m set for the slots whose output begins at
//     the step, texels (1 + q, i) = the weights of slots 4q .. 4q + 3 as
//     f32 bits (under REFERENCE, their telescoped tail sums)
//   Bindings a variant does not read or write still need a resource bound.
//
// Overrides:
//   override EDGE: u32 = 0u   range 0..=3: 0 = indices are in range, 1 clamp,
//     2 reflect (half-sample symmetric), 3 wrap
//   override NONFINITE: u32 = 0u   range 0..=2: 0 propagate (an output channel
//     whose taps saw NaN or infinity, found from the bits, is NaN), 1 such
//     values read as 0, 2 the host checked that none exist
//   override SRC_CHANNELS: u32 = 0u   range 0..=4: 0 reads working values
//     (src_f32 or src_buf); 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA: stored
//     samples in src_raw, converted to working values on load (grey in the
//     red lane alone, missing alpha 1)
//   override SRC_BYTES: u32 = 1u   range 1..=4: bytes per stored sample: 1
//     and 2 are codes of 8 and 16 bits, 4 an f32 (3 is not a size)
//   override DST_CHANNELS: u32 = 0u   range 0..=4: 0 writes working values
//     (dst_f32); 1 to 4 as SRC_CHANNELS: stored samples in dst_raw (grey
//     is the red lane; alpha the alpha lane)
//   override DST_BYTES: u32 = 1u   range 1..=4: as SRC_BYTES, for dst_raw:
//     codes are clamped and rounded (quantise), f32 written as it is
//   override GREY: bool = false   range false..=true: the source is grey (its
//     value in the red lane alone): a colour output repeats it
//   override DECODE: bool = false   range false..=true: stored integer colour
//     is sRGB: decode it through lut on load (alpha stays linear)
//   override PREMULTIPLY: bool = false   range false..=true: multiply stored
//     colour by alpha on load
//   override ENCODE: bool = false   range false..=true: encode colour to sRGB
//     before an integer store (the working values are linear)
//   override LINEARISE: bool = false   range false..=true: decode colour to
//     linear before an f32 store (the working values are sRGB-encoded)
//   override UNPREMULTIPLY: bool = false   range false..=true: divide colour
//     by alpha before a stored store (alpha < 0.5/255 gives 0)
//   override BLOCK_SPAN: u32 = 1u   range 1..=24: pixels per block (pass_h4,
//     pass_v4, pass_hv), the largest span of the table's blocks
//   override REPEAT: u32 = 4u   range 1..=16: rows (pass_h4) or columns
//     (pass_v4) each block invocation runs with the same weights
//   override SRC_BUF: bool = false   range false..=true: read the source from
//     src_buf (sized by params.src_width / src_height) instead of src_f32
//   override SLOTS: u32 = 1u   range 1..=16: outputs in flight (pass_hv)
//   override SEGMENT: u32 = 64u   range 1..=4096: output rows per segment
//     (pass_hv); the schedule's segments must be this long (nyquist's host
//     code: crate::fused::SEGMENT_ROWS)
//   override REACH_LO: u32 = 0u   range 0..=4294967295: byte k (bits 8k ..
//     8k + 7) is the first block pixel that output k of any block weighs
//     (pass_h4, pass_v4, pass_hv)
//   override REACH_HI: u32 = 404232216u   range 0..=4294967295: byte k is
//     one past the last block pixel that output k of any block weighs (the
//     default, 24 in each byte, is every pixel). The block kernels load
//     and multiply-add only inside these reaches (the host's block_reach)
//   override ROW_SYNC: bool = false   range false..=true: pass_hv opens
//     each step with a workgroup barrier. For CPU adapters: llvmpipe runs
//     a workgroup's SIMD groups one after another up to a barrier, so
//     without one each group walks its segment's source rows alone, in
//     strips too far apart for the hardware prefetchers; with one, the
//     workgroup reads each row in turn, in order. The same bits either way.
//   override WHOLE_BLOCKS: bool = false   range false..=true: every block of
//     pass_h4 and pass_hv lies inside its row (dst_width and dst_stride are
//     multiples of 4): their working-value stores skip the per-output width
//     tests. The same bits either way.
//   override ONE_FINISH: bool = false   range false..=true: at most one
//     output row finishes after each step of the schedule (nyquist splits
//     the few double finishes of a downscale's trimmed bottom edge into
//     zero-weight steps, crate::fused::Schedule::split_finishes): pass_hv
//     writes it under an if instead of looping over the finished rows,
//     which costs llvmpipe more than the steps the split adds. The same
//     bits either way where the intermediate is finite (see Accuracy for
//     one that is not).
//   override REFERENCE: bool = false   range false..=true: sum as
//     differences from a reference pixel (common/reference.wgsl): pass_h
//     and pass_v take each output's middle tap, pass_h4 and pass_v4 the
//     block pixel its table header names in each row or column (inside
//     every output's taps, so the reference is local to each). Only where
//     every row's weights sum to 1: not with zero edges or a cut window.
//     pass_hv takes the block's pixel in each step's row for its
//     horizontal sums and telescopes its vertical ones (see fused_step):
//     the schedule then holds tail sums of the weights, and each step
//     texel's z the slots whose output begins at it.
//
// struct Params (uniform, 32 bytes):
//   offset 0 dst_width: u32    output pixels per row
//   offset 4 rows: u32         output rows in this dispatch
//   offset 8 row0: u32         first output row of this dispatch
//   offset 12 dst_stride: u32  pixels between output rows in dst
//   offset 16 src_width: u32   source size, read when SRC_BUF
//   offset 20 src_height: u32
//   offset 24 src_stride: u32  pixels between source rows in src_buf
//   offset 28 src_row0: u32    the source row at src_buf index 0
//
// Accuracy: as resample.wgsl (f32 sums, f32 weights; under REFERENCE a
// flat neighbourhood of the reference comes back exactly). Integer stores clamp
// to [0, 1] and round to nearest, ties away from zero; NaN stores 0. Values
// near the f32 limit (which nyquist's host scales down first,
// crate::gpu::headroom) can overflow a first pass to infinity, which the
// second pass then carries (as NaN where a block kernel weighs it by 0
// inside the output's reach; in pass_hv, in every slot that weighs it by
// 0, up to SLOTS rows away); the f64 reference stays finite there. So the
// reach leaves every output bit as the whole span gives it only where the
// intermediate is finite, and up to the sign of zero on a device that
// flushes subnormal results. A split schedule's zero-weight steps (see
// ONE_FINISH) add 0 x inf = NaN to the slots in flight where the
// intermediate overflowed.

struct Params {
    dst_width: u32,
    rows: u32,
    row0: u32,
    dst_stride: u32,
    src_width: u32,
    src_height: u32,
    src_stride: u32,
    src_row0: u32,
}

override EDGE: u32 = 0u;
override NONFINITE: u32 = 0u;
override SRC_CHANNELS: u32 = 0u;
override SRC_BYTES: u32 = 1u;
override DST_CHANNELS: u32 = 0u;
override DST_BYTES: u32 = 1u;
override GREY: bool = false;
override DECODE: bool = false;
override PREMULTIPLY: bool = false;
override ENCODE: bool = false;
override LINEARISE: bool = false;
override UNPREMULTIPLY: bool = false;
override BLOCK_SPAN: u32 = 1u;
override REPEAT: u32 = 4u;
override SRC_BUF: bool = false;
override SLOTS: u32 = 1u;
override SEGMENT: u32 = 64u;
override REACH_LO: u32 = 0u;
override REACH_HI: u32 = 404232216u;
override ROW_SYNC: bool = false;
override WHOLE_BLOCKS: bool = false;
override ONE_FINISH: bool = false;
override REFERENCE: bool = false;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var table: texture_storage_2d<rgba32uint, read>;
@group(0) @binding(2) var src_f32: texture_storage_2d<rgba32float, read>;
@group(0) @binding(3) var src_raw: texture_storage_2d<rgba32uint, read>;
@group(0) @binding(4) var lut: texture_storage_2d<r32float, read>;
@group(0) @binding(5) var<storage, read_write> dst_f32: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> dst_raw: array<vec4<u32>>;
@group(0) @binding(7) var<storage, read> src_buf: array<vec4<f32>>;
@group(0) @binding(8) var schedule: texture_storage_2d<rgba32uint, read>;

// #include nonfinite.wgsl
// #include reference.wgsl

// A value as a tap reads it: under NONFINITE 1, NaN and infinity read as 0.
fn screen(v: vec4<f32>) -> vec4<f32> {
    if (NONFINITE == NONFINITE_ZERO) {
        return select(v, vec4<f32>(0.0), nonfinite(v));
    }
    return v;
}

// Channels that saw a NaN or infinite tap, under NONFINITE 0. Found from
// the loaded bits, which no compiler may change: one that assumes finite
// floats may fold away a NaN that arithmetic would have carried.
fn seen(bad: vec4<bool>, v: vec4<f32>) -> vec4<bool> {
    if (NONFINITE == NONFINITE_PROPAGATE) {
        return bad | nonfinite(v);
    }
    return bad;
}

// The output value: NaN in the channels that saw a non-finite tap.
fn finish(acc: vec4<f32>, bad: vec4<bool>) -> vec4<f32> {
    if (NONFINITE == NONFINITE_PROPAGATE) {
        return select(acc, nan4(), bad);
    }
    return acc;
}

// #include edge.wgsl

// Word i (0 ..= 3) of a texel.
fn pick4(v: vec4<u32>, i: u32) -> u32 {
    return select(select(v.x, v.y, i == 1u), select(v.z, v.w, i == 3u), i >= 2u);
}

// The linear value of an sRGB code of SRC_BYTES bytes.
fn decode(code: u32) -> f32 {
    let row = select(0u, 1u + (code >> 8u), SRC_BYTES == 2u);
    return textureLoad(lut, vec2<u32>(code & 255u, row)).x;
}

// Sample c of the stored pixel whose first byte is byte o of texel lo (hi
// is the next texel), as a working value before premultiplication.
fn raw_sample(lo: vec4<u32>, hi: vec4<u32>, o: u32, c: u32, colour: bool) -> f32 {
    let b = o + c * SRC_BYTES;
    let word = pick4(select(lo, hi, b >= 16u), (b / 4u) % 4u);
    if (SRC_BYTES == 4u) {
        return bitcast<f32>(word);
    }
    let mask = select(0xffu, 0xffffu, SRC_BYTES == 2u);
    let code = (word >> (8u * (b % 4u))) & mask;
    if (DECODE && colour) {
        return decode(code);
    }
    return f32(code) / f32(mask);
}

// The working value of stored pixel (x, y): grey in the red lane alone,
// missing alpha 1, colour premultiplied under PREMULTIPLY.
fn load_raw(x: i32, y: i32) -> vec4<f32> {
    let bpp = SRC_CHANNELS * SRC_BYTES;
    let first = u32(x) * bpp;
    let t = i32(first / 16u);
    let o = first % 16u;
    let lo = textureLoad(src_raw, vec2<i32>(t, y));
    var hi = lo;
    // Pixels of 3, 6 or 12 bytes can run into the next texel.
    if (bpp % 3u == 0u && o + bpp > 16u) {
        hi = textureLoad(src_raw, vec2<i32>(t + 1, y));
    }
    var p = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    p.r = raw_sample(lo, hi, o, 0u, true);
    if (SRC_CHANNELS >= 3u) {
        p.g = raw_sample(lo, hi, o, 1u, true);
        p.b = raw_sample(lo, hi, o, 2u, true);
    }
    if (SRC_CHANNELS == 2u || SRC_CHANNELS == 4u) {
        p.a = raw_sample(lo, hi, o, SRC_CHANNELS - 1u, false);
    }
    if (PREMULTIPLY) {
        p = vec4<f32>(p.rgb * p.a, p.a);
    }
    return p;
}

// The working value at (x, y): linear and premultiplied.
fn load(x: i32, y: i32) -> vec4<f32> {
    if (SRC_CHANNELS > 0u) {
        return load_raw(x, y);
    }
    if (SRC_BUF) {
        return src_buf[(u32(y) - params.src_row0) * params.src_stride + u32(x)];
    }
    return textureLoad(src_f32, vec2<i32>(x, y));
}

// #include srgb.wgsl

// A working value as the stored samples' values: straight alpha, grey
// repeated into colour, sRGB-encoded for integer stores or linear for f32.
fn to_stored(v: vec4<f32>) -> vec4<f32> {
    var c = v;
    if (UNPREMULTIPLY) {
        if (c.a < 0.5 / 255.0) {
            c = vec4<f32>(0.0, 0.0, 0.0, c.a);
        } else {
            c = vec4<f32>(c.rgb / c.a, c.a);
        }
    }
    if (GREY) {
        c = vec4<f32>(c.r, c.r, c.r, c.a);
    }
    if (ENCODE) {
        c = vec4<f32>(encode(c.r), encode(c.g), encode(c.b), c.a);
    }
    if (LINEARISE) {
        c = vec4<f32>(to_linear(c.r), to_linear(c.g), to_linear(c.b), c.a);
    }
    return c;
}

// The bits of stored sample k (of DST_CHANNELS) of the value c.
fn out_code(c: vec4<f32>, k: u32) -> u32 {
    let alpha = (DST_CHANNELS == 2u && k == 1u) || (DST_CHANNELS == 4u && k == 3u);
    var v = select(select(c.r, c.g, k == 1u), c.b, k == 2u);
    if (DST_CHANNELS <= 2u) {
        v = c.r;
    }
    if (alpha) {
        v = c.a;
    }
    if (DST_BYTES == 4u) {
        return bitcast<u32>(v);
    }
    return quantise(v, select(255.0, 65535.0, DST_BYTES == 2u));
}

// Packs stored samples into dst_raw, a word at a time from word `at`.
struct Packer {
    at: u32,
    word: u32,
    fill: u32,
}

fn put_pixel(s: ptr<function, Packer>, v: vec4<f32>) {
    let c = to_stored(v);
    for (var k = 0u; k < DST_CHANNELS; k = k + 1u) {
        (*s).word = (*s).word | (out_code(c, k) << (8u * (*s).fill));
        (*s).fill = (*s).fill + DST_BYTES;
        if ((*s).fill == 4u) {
            dst_raw[(*s).at / 4u][(*s).at % 4u] = (*s).word;
            (*s).at = (*s).at + 1u;
            (*s).word = 0u;
            (*s).fill = 0u;
        }
    }
}

// Stores outputs o .. o + 3 (o a multiple of 4) as stored samples.
fn store_stored(o: u32, a: Acc) {
    var s = Packer(o * DST_CHANNELS * DST_BYTES / 4u, 0u, 0u);
    put_pixel(&s, a.a0);
    put_pixel(&s, a.a1);
    put_pixel(&s, a.a2);
    put_pixel(&s, a.a3);
}

// A single output, as working values (the host never asks a kernel that
// stores single pixels for stored ones: pass_pack follows it).
fn store(i: u32, v: vec4<f32>) {
    dst_f32[i] = v;
}

fn src_size() -> vec2<i32> {
    if (SRC_BUF || SRC_CHANNELS > 0u) {
        return vec2<i32>(i32(params.src_width), i32(params.src_height));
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
    let ref_value = reference(fetch(first + (last - first) / 2, len, fixed, vertical));
    var acc = vec4<f32>(0.0);
    var bad = vec4<bool>(false);
    for (var q = 0u; 4u * q < hdr.y; q = q + 1u) {
        let w = bitcast<vec4<f32>>(textureLoad(table, vec2<u32>(q + 1u, r)));
        let j = first + i32(4u * q);
        let v0 = fetch(j, len, fixed, vertical);
        let v1 = fetch(min(j + 1, last), len, fixed, vertical);
        let v2 = fetch(min(j + 2, last), len, fixed, vertical);
        let v3 = fetch(min(j + 3, last), len, fixed, vertical);
        bad = seen(seen(seen(seen(bad, v0), v1), v2), v3);
        acc = acc + w.x * (v0 - ref_value) + w.y * (v1 - ref_value) + w.z * (v2 - ref_value) + w.w * (v3 - ref_value);
    }
    return finish(ref_value + acc, bad);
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

// A block's weights and mapped indices, one field per pixel (not an
// array: a loop over an array indexed by its counter would not stay in
// registers on every compiler; these are unrolled (shaders/src) and the
// live() guards fold away).
struct Block {
// #for i in 0..24
    w{{i}}: vec4<f32>,
// #end
// #for i in 0..24
    j{{i}}: i32,
// #end
    // The pixel all four outputs read, mapped: where the reference is read.
    jr: i32,
}

fn weight(i: u32, b: u32) -> vec4<f32> {
    return bitcast<vec4<f32>>(textureLoad(table, vec2<u32>(i + 1u, b)));
}

// Table row `b` as a block, along an axis of length `len`; pixels past
// the block's span read its last pixel again (with weight 0).
fn block(b: u32, len: i32) -> Block {
    let hdr = textureLoad(table, vec2<u32>(0u, b));
    let base = bitcast<i32>(hdr.x);
    let last = base + max(i32(hdr.y), 1) - 1;
    var k: Block;
    k.jr = map_edge(base + i32(hdr.z), len);
// #for i in 0..24
    if (live({{i}}u)) { k.w{{i}} = weight({{i}}u, b); k.j{{i}} = map_edge(min(base + {{i}}, last), len); }
// #end
    return k;
}

// The four outputs of a block.
struct Acc {
    a0: vec4<f32>,
    a1: vec4<f32>,
    a2: vec4<f32>,
    a3: vec4<f32>,
}

// Whether output k of every block may weigh block pixel i: REACH_LO and
// REACH_HI hold, per output, the bounds of the pixels it weighs in any
// block. With i and k constants at every call, these fold away, so the
// multiply-adds of weights that are zero in every block are not emitted.
fn in_reach(k: u32, i: u32) -> bool {
    let lo = (REACH_LO >> (8u * k)) & 0xffu;
    let hi = (REACH_HI >> (8u * k)) & 0xffu;
    return i < BLOCK_SPAN && lo <= i && i < hi;
}

// Block pixel i is weighed by some output.
fn live(i: u32) -> bool {
    return in_reach(0u, i) || in_reach(1u, i) || in_reach(2u, i) || in_reach(3u, i);
}

// Adds block pixel i's value v, weighted by w, into the outputs whose
// reach holds i.
fn mac(a: ptr<function, Acc>, i: u32, w: vec4<f32>, v: vec4<f32>) {
    if (in_reach(0u, i)) { (*a).a0 = (*a).a0 + w.x * v; }
    if (in_reach(1u, i)) { (*a).a1 = (*a).a1 + w.y * v; }
    if (in_reach(2u, i)) { (*a).a2 = (*a).a2 + w.z * v; }
    if (in_reach(3u, i)) { (*a).a3 = (*a).a3 + w.w * v; }
}

// One load call, not one per axis: drivers compile every inlined copy
// before folding the dead ones, and this runs once per block pixel.
fn pick(j: i32, fixed: i32, vertical: bool) -> vec4<f32> {
    let xy = select(vec2<i32>(j, fixed), vec2<i32>(fixed, j), vertical);
    return load(xy.x, xy.y);
}

// The block's four sums at `fixed` (a row for pass_h4, a column for
// pass_v4), as differences from the reference r.
fn block_sums(k: Block, fixed: i32, vertical: bool, r: vec4<f32>) -> Acc {
    var a = Acc(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
// #for i in 0..24
    if (live({{i}}u)) { mac(&a, {{i}}u, k.w{{i}}, pick(k.j{{i}}, fixed, vertical) - r); }
// #end
    return a;
}

// The block's reference at `fixed` (under REFERENCE): the pixel the table
// names, which lies in the taps of all four outputs, so that an outlier
// elsewhere costs none of them accuracy.
fn block_reference(k: Block, fixed: i32, vertical: bool) -> vec4<f32> {
    if (!REFERENCE) {
        return vec4<f32>(0.0);
    }
    return reference(pick(k.jr, fixed, vertical));
}

// Sums of differences from r, as values.
fn plus(a: Acc, r: vec4<f32>) -> Acc {
    if (!REFERENCE) {
        return a;
    }
    return Acc(a.a0 + r, a.a1 + r, a.a2 + r, a.a3 + r);
}

// Writes the outputs of block a (columns x .. x + 3, at dst index o ..
// o + 3) that lie inside the row. Stored values go out whole (o is a
// multiple of 4, and the row's padding takes outputs past its end); under
// WHOLE_BLOCKS every block lies inside: no test per output.
fn store_block(o: u32, x: u32, a: Acc) {
    if (DST_CHANNELS > 0u) {
        store_stored(o, a);
        return;
    }
    if (WHOLE_BLOCKS) {
        store(o, a.a0);
        store(o + 1u, a.a1);
        store(o + 2u, a.a2);
        store(o + 3u, a.a3);
        return;
    }
    store(o, a.a0);
    if (x + 1u < params.dst_width) { store(o + 1u, a.a1); }
    if (x + 2u < params.dst_width) { store(o + 2u, a.a2); }
    if (x + 3u < params.dst_width) { store(o + 3u, a.a3); }
}

@compute @workgroup_size(64, 1, 1)
fn pass_h4(@builtin(global_invocation_id) gid: vec3<u32>) {
    let b = gid.x;
    if (4u * b >= params.dst_width) {
        return;
    }
    let k = block(b, src_size().x);
    for (var rep = 0u; rep < REPEAT; rep = rep + 1u) {
        let y = gid.y * REPEAT + rep;
        if (y >= params.rows) {
            break;
        }
        let r = block_reference(k, i32(params.row0 + y), false);
        let a = block_sums(k, i32(params.row0 + y), false, r);
        store_block(y * params.dst_stride + 4u * b, 4u * b, plus(a, r));
    }
}

@compute @workgroup_size(64, 1, 1)
fn pass_v4(@builtin(global_invocation_id) gid: vec3<u32>) {
    let y = 4u * gid.y;
    if (y >= params.rows) {
        return;
    }
    let k = block(params.row0 / 4u + gid.y, src_size().y);
    for (var rep = 0u; rep < REPEAT; rep = rep + 1u) {
        let x = gid.x * REPEAT + rep;
        if (x >= params.dst_width) {
            break;
        }
        let r = block_reference(k, i32(x), true);
        let a = plus(block_sums(k, i32(x), true, r), r);
        let o = y * params.dst_stride + x;
        store(o, a.a0);
        if (y + 1u < params.rows) { store(o + params.dst_stride, a.a1); }
        if (y + 2u < params.rows) { store(o + 2u * params.dst_stride, a.a2); }
        if (y + 3u < params.rows) { store(o + 3u * params.dst_stride, a.a3); }
    }
}

@compute @workgroup_size(64, 1, 1)
fn pass_pack(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = 4u * gid.x;
    if (x >= params.dst_width || gid.y >= params.rows) {
        return;
    }
    // The source rows are padded past dst_width: the block reads whole.
    let i = (params.row0 + gid.y - params.src_row0) * params.src_stride + x;
    let a = Acc(src_buf[i], src_buf[i + 1u], src_buf[i + 2u], src_buf[i + 3u]);
    store_stored(gid.y * params.dst_stride + x, a);
}

// The outputs in flight in pass_hv: slot m is output row r + m (four
// columns each). Fields, not an array, for the reason Block gives.
struct Slots {
// #for i in 0..16
    s{{i}}: Acc,
// #end
}

// A slot plus w times the four horizontal values h. (By value: naga 30's
// SPIR-V writer fails on a pointer to a struct member passed to a function.)
fn add(a: Acc, w: f32, h: Acc) -> Acc {
    return Acc(a.a0 + w * h.a0, a.a1 + w * h.a1, a.a2 + w * h.a2, a.a3 + w * h.a3);
}

// A slot after one step: h where its output begins here (only under
// REFERENCE, where entries are set), else plus w times x. A select, not a
// branch: llvmpipe then keeps the slots in registers.
fn step_slot(a: Acc, w: f32, x: Acc, h: Acc, begins: bool) -> Acc {
    let b = add(a, w, x);
    if (!REFERENCE) {
        return b;
    }
    return Acc(select(b.a0, h.a0, begins), select(b.a1, h.a1, begins), select(b.a2, h.a2, begins), select(b.a3, h.a3, begins));
}

// b where `pick_b`, else a.
fn select_acc(a: Acc, b: Acc, pick_b: bool) -> Acc {
    if (pick_b) {
        return b;
    }
    return a;
}

// a less b, by output.
fn minus(a: Acc, b: Acc) -> Acc {
    return Acc(a.a0 - b.a0, a.a1 - b.a1, a.a2 - b.a2, a.a3 - b.a3);
}

fn slot_weights(q: u32, i: u32) -> vec4<f32> {
    return bitcast<vec4<f32>>(textureLoad(schedule, vec2<u32>(q + 1u, i)));
}

// Finishes one output row: writes row r of block b from slot 0 (where
// the block is in the row) and shifts the slots down, the last one
// zeroed.
fn finish_row(s: ptr<function, Slots>, r: u32, b: u32, in_row: bool) {
    let zero = Acc(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    if (in_row) { store_block(r * params.dst_stride + 4u * b, 4u * b, (*s).s0); }
// #for i in 0..15
    if (SLOTS > {{i+1}}u) { (*s).s{{i}} = (*s).s{{i+1}}; } else if (SLOTS == {{i+1}}u) { (*s).s{{i}} = zero; }
// #end
    if (SLOTS == 16u) { (*s).s15 = zero; }
}

// One step i of pass_hv after its horizontal sums h: adds them into the
// slots with the step's weights, then writes the `finished` outputs that
// finish after it (rows r, r + 1, ...; block b, where in_row) and shifts
// the slots down. Under REFERENCE the sums telescope
// (crate::fused::Schedule::telescoped): a slot whose output begins at
// this step (its bit in `entries`) takes h, the others add their weight
// times d, h less the step before's.
fn fused_step(s: ptr<function, Slots>, r: ptr<function, u32>, i: u32, finished: u32, h: Acc, d: Acc, entries: u32, b: u32, in_row: bool) {
    let w0 = slot_weights(0u, i);
    var w1 = vec4<f32>(0.0);
    if (SLOTS > 4u) { w1 = slot_weights(1u, i); }
    var w2 = vec4<f32>(0.0);
    if (SLOTS > 8u) { w2 = slot_weights(2u, i); }
    var w3 = vec4<f32>(0.0);
    if (SLOTS > 12u) { w3 = slot_weights(3u, i); }
    let x = select_acc(h, d, REFERENCE);
// #for i in 0..16
    if (SLOTS > {{i}}u) { (*s).s{{i}} = step_slot((*s).s{{i}}, w{{i/4}}[{{i%4}}], x, h, (entries & (1u << {{i}}u)) != 0u); }
// #end
    // Under ONE_FINISH (at most one output row finishes per step) an
    // if, not a loop, which llvmpipe runs faster.
    if (ONE_FINISH) {
        if (finished > 0u) {
            finish_row(s, *r, b, in_row);
            *r = *r + 1u;
        }
    } else {
        for (var f = 0u; f < finished; f = f + 1u) {
            finish_row(s, *r, b, in_row);
            *r = *r + 1u;
        }
    }
}

@compute @workgroup_size(64, 1, 1)
fn pass_hv(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    // The workgroup's segment (uniform across it, so that the steps and
    // their barriers are too); invocations past the row's end repeat the
    // last block and store nothing.
    if (wid.y * SEGMENT >= params.rows) {
        return;
    }
    let b = gid.x;
    let in_row = 4u * b < params.dst_width;
    let k = block(min(b, (params.dst_width - 1u) / 4u), src_size().x);
    let seg = textureLoad(schedule, vec2<u32>(0u, params.row0 / SEGMENT + wid.y));
    var s: Slots;
    var r = seg.z - params.row0;
    // The step before's horizontal sums (under REFERENCE).
    var before = Acc(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    for (var i = seg.x; i < seg.x + seg.y; i = i + 1u) {
        if (ROW_SYNC) {
            workgroupBarrier();
        }
        let step = textureLoad(schedule, vec2<u32>(0u, i));
        let row = bitcast<i32>(step.x);
        let rv = block_reference(k, row, false);
        let h = plus(block_sums(k, row, false, rv), rv);
        var d = h;
        if (REFERENCE) {
            d = minus(h, before);
            before = h;
        }
        fused_step(&s, &r, i, step.y, h, d, step.z, b, in_row);
    }
}
