// polar.wgsl: one polar (EWA) resampling pass over linear RGBA f32: each output is the weighted mean of the input pixels in its ellipse.
// SPDX-License-Identifier: MIT OR Apache-2.0
// Generated from shaders/src/polar.wgsl by `make shaders`: edit that file, not this one.
// Part of nyquist. CPU twin: src/cpu/polar.rs (same loop order).
//
// Entry points (one invocation per output pixel of the tile; dispatch
// (ceil(dst_width / 8), ceil(dst_rows / 8), 1)):
//   entry polar @workgroup_size(8, 8, 1)
//     output (i, j) = sum over the box cols(i) x rows(j), taps with r < radius,
//     of K(r) * src[map(y - rect_y)][map(x - rect_x)], divided by the sum of K(r), where
//     r = length((d0x + (x - lox) * inv_sx, d0y + (y - loy) * inv_sy))
//     (only the columns of each row that can lie in the disc are visited)
//
// Bindings (all group 0):
//   @group(0) @binding(0) var<uniform> params: Params
//   @group(0) @binding(1) var<storage, read> reach: array<vec4<u32>>
//   @group(0) @binding(2) var<storage, read> lut: array<f32>
//   @group(0) @binding(3) var<storage, read> src: array<vec4<f32>>
//   @group(0) @binding(4) var<storage, read_write> dst: array<vec4<f32>>
//   src is src_rows x src_width RGBA f32 pixels, row-major: the input
//   rectangle whose top-left pixel has input index (rect_x, rect_y). The host
//   either gathers it already mapped by the edge mode (EDGE = 0; zero edges
//   read 0 outside the image), or binds a band of a whole image's rows
//   (rect 0, 0) and lets EDGE map each tap over img_rows rows, pixel
//   (x, y) of the image at src[src_origin + y * src_width + x] (ZERO: 0 outside
//   the image). dst is dst_rows x dst_width pixels from dst[dst_base], or under PARTIAL
//   two per output,
//   (sum K * value) and (sum K, sum |K|, 0, 0), six with ANTIRING: then the
//   soft-range sums hi_w, hi_s, lo_w, lo_s (see `ring`)
//
// Overrides:
//   override EDGE: u32 = 0u   range 0..=3: 0 = tap indices are in range (a gathered
//     rectangle, or renormalised reaches), 1 = clamp, 2 = reflect (half-sample
//     symmetric), 3 = wrap
//   override NONFINITE: u32 = 0u   range 0..=2: what a NaN or infinity in src does
//     (found from the bits): 0 = propagate: the output channels whose taps
//     include one are NaN; 1 = zero: such values read as 0; 2 = the host
//     checked: none exist, no checks
//   override REFERENCE: bool = false   range false..=true: sum the differences
//     from the pixel under the centre (common/reference.wgsl); not with zero
//     edges, whose outside taps weigh without reading
//   override PARTIAL: bool = false   range false..=true: src holds only part of
//     each output's box: write the raw sums for the host to add up and divide
//     (a box larger than the loop budget, or than a binding)
//   override ANTIRING: bool = false   range false..=true: pull each output into
//     the soft range of its main lobe's taps, by params.antiring (libplacebo's
//     polar anti-ringing; under PARTIAL the four range sums follow the raw sums)
//   override ZERO: bool = false   range false..=true: taps outside the image
//     read 0 (zero edges on a bound image, with EDGE = 0)
//
// struct Params (uniform, 80 bytes):
//   offset 0 src_width: u32    pixels per src row (the row stride)
//   offset 4 src_rows: u32     rows in src
//   offset 8 dst_width: u32    outputs per dst row in this tile
//   offset 12 dst_rows: u32    output rows in this tile
//   offset 16 rect_x: i32      input column of src's first column
//   offset 20 rect_y: i32      input row of src's first row
//   offset 24 col0: u32        reach index of the tile's first output column
//   offset 28 row0: u32        reach index of the tile's first output row
//   offset 32 rows_at: u32     reach index of output row 0 (the job's output width)
//   offset 36 lut_last: u32    index of lut's last entry (N - 1)
//   offset 40 radius: f32      the kernel's radius R, in kernel units
//   offset 44 lut_scale: f32   (N - 1) / R: table entries per kernel unit
//   offset 48 inv_sx: f32      1 / the horizontal widening
//   offset 52 inv_sy: f32      1 / the vertical widening
//   offset 56 guard: f32       a sum of weights at most guard * sum |K| is no sum
//   offset 60 antiring: f32   anti-ringing strength, 0 to 1 (with ANTIRING)
//   offset 64 ar_radius: f32  the main lobe's radius (the kernel's first zero), kernel units
//   offset 68 img_rows: u32   rows of the image that EDGE maps over (src_rows for a rectangle)
//   offset 72 src_origin: i32 index in src of image pixel (0, 0), which may lie outside a band
//   offset 76 dst_base: u32   index in dst of this tile's first output
//
// Reach (vec4<u32>, 16 bytes), one per output column, then one per row: x =
//   first input index lo (an i32, bit-cast), y = count, z = d0 (an f32,
//   bit-cast): the offset of lo from the centre in kernel units, w = the
//   index under the centre (an i32), inside the box. The box of output (i, j)
//   is [lo_i, lo_i + count_i) x [lo_j, lo_j + count_j); lo and lo + count
//   never decrease along an axis, so a group's boxes span from its first
//   reach's lo to its last reach's end.
//
// Table: lut[k] = K(R * k / lut_last) in f32 (the last entry K's limit
// from inside), read with linear interpolation at t = r * lut_scale. Its error against f64 is stated
// in src/polar.rs (LUT_ENTRIES) and measured by tests/library/polar.rs.
//
// Accuracy: an f32 sum of n taps errs by about n * 2^-24 * sum |K x|, plus
// the table's error; under REFERENCE a flat region comes back exactly. A
// sum of weights at most guard times their L1 norm reads the pixel under the
// centre.

struct Params {
    src_width: u32,
    src_rows: u32,
    dst_width: u32,
    dst_rows: u32,
    rect_x: i32,
    rect_y: i32,
    col0: u32,
    row0: u32,
    rows_at: u32,
    lut_last: u32,
    radius: f32,
    lut_scale: f32,
    inv_sx: f32,
    inv_sy: f32,
    guard: f32,
    antiring: f32,
    ar_radius: f32,
    img_rows: u32,
    src_origin: i32,
    dst_base: u32,
}

override EDGE: u32 = 0u;
override NONFINITE: u32 = 0u;
override REFERENCE: bool = false;
override PARTIAL: bool = false;
override ANTIRING: bool = false;
override ZERO: bool = false;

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

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> reach: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read> lut: array<f32>;
@group(0) @binding(3) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec4<f32>>;

// Input pixel (x, y), an index before edge mapping, from the rectangle.
fn texel(x: i32, y: i32) -> vec4<f32> {
    let w = i32(params.src_width);
    let mx = map_edge(x - params.rect_x, w);
    let my = map_edge(y - params.rect_y, i32(params.img_rows));
    if (ZERO && (mx < 0 || mx >= w || my < 0 || my >= i32(params.img_rows))) {
        return vec4<f32>(0.0);
    }
    return src[u32(params.src_origin + my * w + mx)];
}

// One output's running sums, and its main lobe's soft-range sums.
struct Acc {
    sum: vec4<f32>,
    wsum: f32,
    l1: f32,
    bad: vec4<bool>,
    hi_w: vec4<f32>,
    hi_s: vec4<f32>,
    lo_w: vec4<f32>,
    lo_s: vec4<f32>,
}

fn acc0() -> Acc {
    let z = vec4<f32>(0.0);
    return Acc(z, 0.0, 0.0, vec4<bool>(false), z, z, z, z);
}

// x^32, by five squarings.
fn pow32(x: vec4<f32>) -> vec4<f32> {
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let x16 = x8 * x8;
    return x16 * x16;
}

// A main-lobe tap's share of the soft range (libplacebo's polar
// anti-ringing): hi weighs each value v by w (v + 0.1)^32, lo weighs 1 - v
// by w (1.1 - v)^32, so that their means lean to the largest and the
// smallest value.
fn ring(acc: ptr<function, Acc>, w: f32, p: vec4<f32>) {
    let hw = w * pow32(p + 0.1);
    let lw = w * pow32(1.1 - p);
    (*acc).hi_w += hw;
    (*acc).hi_s += hw * p;
    (*acc).lo_w += lw;
    (*acc).lo_s += lw * (1.0 - p);
}

// The output pulled toward its soft range [lo, hi] by params.antiring
// (their mean where they cross).
fn pull(acc: Acc, v: vec4<f32>) -> vec4<f32> {
    if (!ANTIRING) {
        return v;
    }
    let z = vec4<f32>(0.0);
    let live = (acc.hi_w > z) & (acc.lo_w > z);
    let hi = acc.hi_s / select(vec4<f32>(1.0), acc.hi_w, live);
    let lo = 1.0 - acc.lo_s / select(vec4<f32>(1.0), acc.lo_w, live);
    let t = select(clamp(v, min(lo, hi), max(lo, hi)), 0.5 * (lo + hi), lo > hi);
    return select(v, mix(v, t, params.antiring), live);
}

// The footprint of one output: its reach on each axis.
struct Box {
    x: vec4<u32>,
    y: vec4<u32>,
}

fn lo(r: vec4<u32>) -> i32 {
    return bitcast<i32>(r.x);
}

fn end(r: vec4<u32>) -> i32 {
    return bitcast<i32>(r.x) + i32(r.y);
}

// K(r) from the table, for r < radius.
fn weight(r: f32) -> f32 {
    let t = r * params.lut_scale;
    let k = min(u32(t), params.lut_last - 1u);
    let f = t - f32(k);
    return mix(lut[k], lut[k + 1u], f);
}

// Adds the taps of `b` in columns [x0, x1) and rows [y0, y1) (input
// indices), reading src.
fn add_src(acc: ptr<function, Acc>, b: Box, r: vec4<f32>, x0: i32, x1: i32, y0: i32, y1: i32) {
    let dx = bitcast<f32>(b.x.z);
    let dy = bitcast<f32>(b.y.z);
    for (var y = y0; y < y1; y++) {
        let v = dy + f32(y - lo(b.y)) * params.inv_sy;
        let span = disc_span(b, v, x0, x1);
        for (var x = span.x; x < span.y; x++) {
            let u = dx + f32(x - lo(b.x)) * params.inv_sx;
            let d = sqrt(u * u + v * v);
            if (d < params.radius) {
                let w = weight(d);
                let p = texel(x, y);
                add(acc, w, p, r);
                if (ANTIRING && d < params.ar_radius) {
                    ring(acc, w, select(p, vec4<f32>(0.0), nonfinite(p)));
                }
            }
        }
    }
}

// The columns of [x0, x1) whose pixel can lie in the disc on the row at
// kernel offset v: |u| < sqrt(R^2 - v^2), widened by one pixel each side
// so that rounding never drops a tap (each tap still checks d < R).
fn disc_span(b: Box, v: f32, x0: i32, x1: i32) -> vec2<i32> {
    let half = sqrt(max(params.radius * params.radius - v * v, 0.0)) / params.inv_sx;
    let c = f32(lo(b.x)) - bitcast<f32>(b.x.z) / params.inv_sx;
    let a = i32(floor(c - half)) - 1;
    let e = i32(ceil(c + half)) + 2;
    return vec2<i32>(max(x0, a), min(x1, e));
}

// One tap under the NONFINITE policy, as a difference from r.
fn add(acc: ptr<function, Acc>, w: f32, p: vec4<f32>, r: vec4<f32>) {
    (*acc).wsum += w;
    (*acc).l1 += abs(w);
    if (NONFINITE == NONFINITE_UNNEEDED) {
        (*acc).sum += w * (p - r);
        return;
    }
    let nf = nonfinite(p);
    (*acc).bad = (*acc).bad | nf;
    (*acc).sum += w * (select(p, vec4<f32>(0.0), nf) - r);
}

fn box_of(i: u32, j: u32) -> Box {
    return Box(reach[params.col0 + i], reach[params.rows_at + params.row0 + j]);
}

// The pixel under the centre, read from src (inside the rectangle unless
// PARTIAL).
fn centre(b: Box) -> vec4<f32> {
    if (PARTIAL) {
        return vec4<f32>(0.0);
    }
    return texel(bitcast<i32>(b.x.w), bitcast<i32>(b.y.w));
}

fn finish(acc: Acc, c: vec4<f32>, r: vec4<f32>, i: u32, j: u32) {
    let o = params.dst_base + j * params.dst_width + i;
    if (PARTIAL) {
        let n = select(2u, 6u, ANTIRING);
        dst[n * o] = select(acc.sum, nan4(), acc.bad & vec4<bool>(NONFINITE == NONFINITE_PROPAGATE));
        dst[n * o + 1u] = vec4<f32>(acc.wsum, acc.l1, 0.0, 0.0);
        if (ANTIRING) {
            dst[n * o + 2u] = acc.hi_w;
            dst[n * o + 3u] = acc.hi_s;
            dst[n * o + 4u] = acc.lo_w;
            dst[n * o + 5u] = acc.lo_s;
        }
        return;
    }
    let ok = acc.wsum > params.guard * acc.l1 && acc.wsum > 0.0;
    var v = select(select(c, vec4<f32>(0.0), nonfinite(c)), r + acc.sum / acc.wsum, ok);
    v = pull(acc, v);
    if (NONFINITE == NONFINITE_PROPAGATE) {
        v = select(v, nan4(), acc.bad);
    }
    dst[o] = v;
}

@compute @workgroup_size(8, 8, 1)
fn polar(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_width || gid.y >= params.dst_rows) {
        return;
    }
    let b = box_of(gid.x, gid.y);
    let c = centre(b);
    let r = reference(c);
    var acc = acc0();
    // Under PARTIAL the rectangle holds part of the box: clipped to it.
    // Otherwise it holds all of it, gathered, or EDGE maps what lies
    // outside a whole image.
    var x0 = lo(b.x);
    var x1 = end(b.x);
    var y0 = lo(b.y);
    var y1 = end(b.y);
    if (PARTIAL) {
        x0 = max(x0, params.rect_x);
        x1 = min(x1, params.rect_x + i32(params.src_width));
        y0 = max(y0, params.rect_y);
        y1 = min(y1, params.rect_y + i32(params.src_rows));
    }
    add_src(&acc, b, r, x0, x1, y0, y1);
    finish(acc, c, r, gid.x, gid.y);
}
