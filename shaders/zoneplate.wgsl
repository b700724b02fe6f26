// zoneplate.wgsl: supersampled rendering of z = 1/2 + 1/2 sin(k r^2) with a
// separable pixel filter K, gathering every sample inside K's support
// (samples of neighbouring cells and outside the image count too).
// SPDX-License-Identifier: MIT OR Apache-2.0
// Generated from shaders/src/zoneplate.wgsl by `make shaders`: edit that file, not this one.
// Part of nyquist. CPU twin: src/cpu/zoneplate.rs (same samples, same loop order).
//
// Entry points (one invocation per pixel of the rows [row0, row0 + rows);
// dispatch (ceil(width / 8), ceil(rows / 8), 1)):
//   entry render @workgroup_size(8, 8, 1)
//   entry kernel_values @workgroup_size(64, 1, 1)
//     out[i] = K(bitcast<f32>(spp_map[i])) for i < params.width: the pixel
//     filter alone at chosen f32 arguments (used by the tests); dispatch
//     (ceil(width / 64), 1, 1)
//
// Chunks: one dispatch covers the cell rows cy_lo..=cy_hi (offsets from the
// pixel, within reach_lo..=reach_hi) and the sample indices s0 .. s1 of each
// cell, adding to the running sums in `accum`; flags bit 0 starts the sums,
// bit 1 finishes the pixel. Splitting keeps every invocation under lavapipe's
// limit of 65535 loop iterations per invocation (and every dispatch short).
//
// Bindings (all group 0):
//   @group(0) @binding(0) var<uniform> params: Params
//   @group(0) @binding(1) var<storage, read> spp_map: array<u32>
//     per-cell sample counts, map_rows x map_stride; cell (cx, cy) is at
//     (cy + margin) * map_stride + cx + margin, clamped; read when params.spp == 0
//   @group(0) @binding(2) var<storage, read_write> out: array<f32>
//     rows x width, row-major: the pixels of rows row0 .. row0 + rows
//   @group(0) @binding(3) var<storage, read_write> stats: array<atomic<u32>>
//     [0] = pixels that used the fallback estimator
//   @group(0) @binding(4) var<storage, read_write> accum: array<vec4<f32>>
//     rows x width running sums (sum K/n, sum K z/n, sum |K|/n, 0)
//
// Overrides:
//   override FILTER: u32 = 0u   range 0..=8: 0 box, 1 triangle, 2 cubic (b, c),
//     3 gaussian (sigma), 4 sinc (lobes), 5 windowed sinc (lobes, WINDOW),
//     6 jinc (support: its lobes-th zero; WINDOW, or none), 7 Magic Kernel
//     Sharp 2013, 8 Magic Kernel Sharp 2021
//   override WINDOW: u32 = 0u   range 0..=7: 0 lanczos, 1 hann, 2 hamming,
//     3 blackman, 4 kaiser (beta), 5 welch, 6 jinc, 7 none
//   override PATTERN: u32 = 1u  range 0..=2: 0 grid, 1 jitter, 2 sobol (Owen-scrambled)
//
// struct Params (uniform, 128 bytes):
//   offset 0 width: u32        image width
//   offset 4 height: u32       image height
//   offset 8 row0: u32         first row of this dispatch
//   offset 12 rows: u32        rows in this dispatch
//   offset 16 centre_x: i32    centre in fixed point (x 8192)
//   offset 20 centre_y: i32
//   offset 24 t0: u32          T = round(k / 2pi * 2^70) mod 2^96, little-endian limbs
//   offset 28 t1: u32
//   offset 32 t2: u32
//   offset 36 seed: u32        pattern seed
//   offset 40 spp: u32         samples per cell, or 0 to read spp_map
//   offset 44 margin: u32      spp_map geometry
//   offset 48 map_stride: u32
//   offset 52 map_rows: u32
//   offset 56 reach_lo: i32    cells reached: offsets reach_lo..=reach_hi per axis
//   offset 60 reach_hi: i32
//   offset 64 b: f32           kernel parameters
//   offset 68 c: f32
//   offset 72 sigma: f32
//   offset 76 lobes: f32
//   offset 80 beta: f32
//   offset 84 support: f32
//   offset 88 norm2: f32       (integral of K)^2, for the fallback
//   offset 92 i0_beta: f32     exp(-beta) I0(beta), for the Kaiser window
//   offset 96 cy_lo: i32       cell rows of this chunk (offsets from the pixel)
//   offset 100 cy_hi: i32
//   offset 104 s0: u32         sample indices of this chunk: s0 .. s1
//   offset 108 s1: u32
//   offset 112 flags: u32      bit 0: first chunk (start the sums), bit 1: last (write out)
//   offset 116 pad0: u32
//   offset 120 pad1: u32
//   offset 124 pad2: u32
//
// Estimate: p = sum(K z / n) / sum(K / n) over every sample s in reach, n the
// sample count of s's cell. Where negative lobes cancel, sum(K / n) <= 1/2
// sum(|K| / n), the ratio is unstable: the pixel takes the unbiased
// sum(K z / n) / norm2 and counts in stats[0]. Positive kernels never do.
//
// Exact phase: a sample is a cell corner plus a 13-bit fraction, Q = X * 8192 -
// centre is an integer, and the phase in turns is the top 32 bits of
// (T * (Qx^2 + Qy^2)) mod 2^96, in wrapping u32 arithmetic: exact at any
// radius. sin uses a polynomial on the argument reduced in turns, so the
// accuracy (about 1e-7) does not depend on the adapter's sin.

struct Params {
    width: u32,
    height: u32,
    row0: u32,
    rows: u32,
    centre_x: i32,
    centre_y: i32,
    t0: u32,
    t1: u32,
    t2: u32,
    seed: u32,
    spp: u32,
    margin: u32,
    map_stride: u32,
    map_rows: u32,
    reach_lo: i32,
    reach_hi: i32,
    b: f32,
    c: f32,
    sigma: f32,
    lobes: f32,
    beta: f32,
    support: f32,
    norm2: f32,
    i0_beta: f32,
    cy_lo: i32,
    cy_hi: i32,
    s0: u32,
    s1: u32,
    flags: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

override FILTER: u32 = 0u;
override WINDOW: u32 = 0u;
override PATTERN: u32 = 1u;

// The values of FILTER, WINDOW and PATTERN.
const FILTER_BOX: u32 = 0u;
const FILTER_TRIANGLE: u32 = 1u;
const FILTER_CUBIC: u32 = 2u;         // params.b, params.c
const FILTER_GAUSSIAN: u32 = 3u;      // params.sigma
const FILTER_SINC: u32 = 4u;          // params.lobes
const FILTER_WINDOWED_SINC: u32 = 5u; // params.lobes, WINDOW
const FILTER_JINC: u32 = 6u;          // params.support, WINDOW
const FILTER_MKS2013: u32 = 7u;
const FILTER_MKS2021: u32 = 8u;
const WINDOW_LANCZOS: u32 = 0u;
const WINDOW_HANN: u32 = 1u;
const WINDOW_HAMMING: u32 = 2u;
const WINDOW_BLACKMAN: u32 = 3u;
const WINDOW_KAISER: u32 = 4u;        // params.beta
const WINDOW_WELCH: u32 = 5u;
const WINDOW_JINC: u32 = 6u;
const WINDOW_NONE: u32 = 7u;
const PATTERN_GRID: u32 = 0u;
const PATTERN_JITTER: u32 = 1u;
const PATTERN_SOBOL: u32 = 2u;        // Owen-scrambled

const SUB_BITS: u32 = 13u;
const SUB: i32 = 8192;
const GUARD_FRACTION: f32 = 0.5;
const PI: f32 = 3.14159265358979;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> spp_map: array<u32>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;
@group(0) @binding(3) var<storage, read_write> stats: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> accum: array<vec4<f32>>;

// ---- hashing and sample patterns (twin: src/zoneplate/pattern.rs) ----

fn hash(x: u32) -> u32 {
    let state = x * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn cell_hash(cx: i32, cy: i32) -> u32 {
    return hash(hash(hash(params.seed) ^ bitcast<u32>(cx)) ^ bitcast<u32>(cy));
}

fn sobol_dim1(index: u32) -> u32 {
    var i = index;
    var v = 1u << 31u;
    var r = 0u;
    loop {
        if (i == 0u) { break; }
        if ((i & 1u) != 0u) { r = r ^ v; }
        i = i >> 1u;
        v = v ^ (v >> 1u);
    }
    return r;
}

fn owen_scramble(x: u32, seed: u32) -> u32 {
    var v = reverseBits(x);
    v = v + seed;
    v = v ^ (v * 0x6c50b47cu);
    v = v ^ (v * 0xb82f1e52u);
    v = v ^ (v * 0xc7afe638u);
    v = v ^ (v * 0x8d22f6e6u);
    return reverseBits(v);
}

fn isqrt(v: u32) -> u32 {
    var r = u32(sqrt(f32(v)));
    if (r * r > v) { r = r - 1u; }
    if ((r + 1u) * (r + 1u) <= v) { r = r + 1u; }
    return r;
}

// Fixed-point fractions (0..8191) of sample s of n in cell (cx, cy): grid
// exact, random positions at the middle of one of 4096 steps (odd values).
fn sample_pos(cx: i32, cy: i32, s: u32, n: u32) -> vec2<u32> {
    let full = 1u << SUB_BITS;
    if (PATTERN == PATTERN_GRID) {
        let m = isqrt(n);
        let a = s % m;
        let b = s / m;
        return vec2<u32>(((2u * a + 1u) * full) / (2u * m), ((2u * b + 1u) * full) / (2u * m));
    } else if (PATTERN == PATTERN_JITTER) {
        let m = isqrt(n);
        let a = s % m;
        let b = s / m;
        let h = cell_hash(cx, cy);
        let u = hash(h ^ (2u * s)) >> 20u;
        let v = hash(h ^ (2u * s + 1u)) >> 20u;
        return vec2<u32>(2u * ((a * 4096u + u) / m) + 1u, 2u * ((b * 4096u + v) / m) + 1u);
    }
    let h = cell_hash(cx, cy);
    let x = owen_scramble(reverseBits(s), hash(h ^ 0xa511e9b3u));
    let y = owen_scramble(sobol_dim1(s), hash(h ^ 0x63d83595u));
    return vec2<u32>(2u * (x >> 20u) + 1u, 2u * (y >> 20u) + 1u);
}

// ---- exact phase in wrapping integer arithmetic ----

// 32 x 32 -> 64-bit product as (lo, hi).
fn mul32(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    return vec2<u32>((p00 & 0xffffu) | (mid << 16u), p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u));
}

fn add64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x + b.x;
    return vec2<u32>(lo, a.y + b.y + select(0u, 1u, lo < a.x));
}

// Phase in turns, folded to [-1/4, 1/4] with the same sine, for offsets
// (qx, qy) from the centre in fixed point.
fn phase_folded(qx: i32, qy: i32) -> f32 {
    let ax = u32(abs(qx));
    let ay = u32(abs(qy));
    let q = add64(mul32(ax, ax), mul32(ay, ay));
    let p00 = mul32(params.t0, q.x);
    let p01 = mul32(params.t0, q.y);
    let p10 = mul32(params.t1, q.x);
    let s1 = p00.y + p01.x;
    let c1 = select(0u, 1u, s1 < p00.y);
    let s2 = s1 + p10.x;
    let c2 = select(0u, 1u, s2 < s1);
    let top = p01.y + p10.y + params.t1 * q.y + params.t2 * q.x + c1 + c2;
    // top / 2^32 is the turn fraction; as a signed value it lies in [-1/2, 1/2).
    var v = bitcast<i32>(top);
    // sin(2 pi r) = sin(2 pi (1/2 - r)): fold into [-1/4, 1/4] in integers.
    if (v > 0x40000000) {
        v = bitcast<i32>(0x80000000u - bitcast<u32>(v));
    } else if (v < -0x40000000) {
        v = bitcast<i32>(0x80000000u - bitcast<u32>(v));
    }
    return f32(v) * (1.0 / 4294967296.0);
}

// sin(x) for x in [-pi/2, pi/2]: Taylor series to x^13 (error < 1e-9).
fn sin_poly(x: f32) -> f32 {
    let x2 = x * x;
    return x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0
        + x2 * (-1.0 / 39916800.0 + x2 * (1.0 / 6227020800.0)))))));
}

// ---- kernels (twin: src/filter.rs) ----

// sin(pi x) with x reduced mod 2 and folded to [-1/2, 1/2].
fn sin_pi(x: f32) -> f32 {
    var r = x - 2.0 * round(0.5 * x);
    if (r > 0.5) { r = 1.0 - r; } else if (r < -0.5) { r = -1.0 - r; }
    return sin_poly(PI * r);
}

fn cos_pi(x: f32) -> f32 {
    let r = abs(x - 2.0 * round(0.5 * x));
    return sin_poly(PI * (0.5 - r));
}

fn sinc(x: f32) -> f32 {
    if (abs(x) < 1e-4) {
        let p2 = PI * PI * x * x;
        return 1.0 - p2 / 6.0;
    }
    return sin_pi(x) / (PI * x);
}

// exp(-|x|) * I0(x).
fn bessel_i0_scaled(x: f32) -> f32 {
    let ax = abs(x);
    if (ax < 15.0) {
        let q = ax * ax / 4.0;
        var term = 1.0;
        var sum = 1.0;
        for (var k = 1; k < 80; k = k + 1) {
            let kf = f32(k);
            term = term * q / (kf * kf);
            sum = sum + term;
            if (term < 1e-8 * sum) { break; }
        }
        return sum * exp(-ax);
    }
    var term = 1.0;
    var sum = 1.0;
    for (var k = 1; k < 9; k = k + 1) {
        let kf = f32(k);
        term = term * (2.0 * kf - 1.0) * (2.0 * kf - 1.0) / (kf * 8.0 * ax);
        sum = sum + term;
    }
    return sum / sqrt(2.0 * PI * ax);
}

// J1(pi x) for x >= 0, from rational and asymptotic approximations with
// errors near 1e-8 (Hart's, via Numerical Recipes' bessj1); the phase of the
// asymptotic form in turns (x - 3/4), so that it is reduced exactly.
fn bessel_j1_pi(x: f32) -> f32 {
    let u = PI * x;
    if (u < 8.0) {
        let y = u * u;
        let n = u * (72362614232.0 + y * (-7895059235.0 + y * (242396853.1 + y * (-2972611.439
            + y * (15704.48260 + y * -30.16036606)))));
        let d = 144725228442.0 + y * (2300535178.0 + y * (18583304.74 + y * (99447.43394
            + y * (376.9991397 + y))));
        return n / d;
    }
    let z = 8.0 / u;
    let y = z * z;
    let p = 1.0 + y * (0.183105e-2 + y * (-0.3516396496e-4 + y * (0.2457520174e-5 + y * -0.240337019e-6)));
    let q = 0.04687499995 + y * (-0.2002690873e-3 + y * (0.8449199096e-5 + y * (-0.88228987e-6
        + y * 0.105787412e-6)));
    return sqrt(0.636619772 / u) * (cos_pi(x - 0.75) * p - z * sin_pi(x - 0.75) * q);
}

// 2 J1(pi x) / (pi x), 1 at 0 (as crate::special::jinc).
fn jinc(x: f32) -> f32 {
    let ax = abs(x);
    if (ax < 1e-4) {
        let p2 = PI * PI * x * x;
        return 1.0 - p2 / 8.0;
    }
    return 2.0 * bessel_j1_pi(ax) / (PI * ax);
}

// jinc's first zero: the jinc window's scale.
const JINC_ZERO_1: f32 = 1.2196698912665045;

fn window(t: f32) -> f32 {
    if (WINDOW == WINDOW_NONE) {
        return 1.0;
    } else if (WINDOW == WINDOW_JINC) {
        return jinc(t * JINC_ZERO_1);
    } else if (WINDOW == WINDOW_LANCZOS) {
        return sinc(t);
    } else if (WINDOW == WINDOW_HANN) {
        return 0.5 + 0.5 * cos_pi(t);
    } else if (WINDOW == WINDOW_HAMMING) {
        return 0.54 + 0.46 * cos_pi(t);
    } else if (WINDOW == WINDOW_BLACKMAN) {
        return 0.42 + 0.5 * cos_pi(t) + 0.08 * cos_pi(2.0 * t);
    } else if (WINDOW == WINDOW_KAISER) {
        let s = sqrt(max(1.0 - t * t, 0.0));
        let beta = params.beta;
        return bessel_i0_scaled(beta * s) / params.i0_beta * exp(beta * (s - 1.0));
    }
    return 1.0 - t * t; // WINDOW_WELCH
}

fn kernel(x: f32) -> f32 {
    let ax = abs(x);
    if (FILTER == FILTER_BOX) {
        return select(0.0, 1.0, x >= -0.5 && x < 0.5);
    } else if (FILTER == FILTER_TRIANGLE) {
        return max(1.0 - ax, 0.0);
    } else if (FILTER == FILTER_CUBIC) {
        let b = params.b;
        let c = params.c;
        if (ax < 1.0) {
            return (((12.0 - 9.0 * b - 6.0 * c) * ax + (-18.0 + 12.0 * b + 6.0 * c)) * ax * ax + (6.0 - 2.0 * b)) / 6.0;
        } else if (ax < 2.0) {
            return ((((-b - 6.0 * c) * ax + (6.0 * b + 30.0 * c)) * ax + (-12.0 * b - 48.0 * c)) * ax + (8.0 * b + 24.0 * c)) / 6.0;
        }
        return 0.0;
    } else if (FILTER == FILTER_GAUSSIAN) {
        let s = params.sigma;
        return select(0.0, exp(-x * x / (2.0 * s * s)), ax < 4.0 * s);
    } else if (FILTER == FILTER_SINC) {
        return select(0.0, sinc(x), ax < params.lobes);
    } else if (FILTER == FILTER_JINC) {
        if (ax >= params.support) {
            return 0.0;
        }
        return jinc(x) * window(x / params.support);
    } else if (FILTER == FILTER_MKS2013) {
        if (ax <= 0.5) {
            return 17.0 / 16.0 - 7.0 / 4.0 * ax * ax;
        } else if (ax <= 1.5) {
            return (1.0 - ax) * (7.0 / 4.0 - ax);
        }
        return select(0.0, -(ax - 2.5) * (ax - 2.5) / 8.0, ax < 2.5);
    } else if (FILTER == FILTER_MKS2021) {
        if (ax <= 0.5) {
            return 577.0 / 576.0 - 239.0 / 144.0 * ax * ax;
        } else if (ax <= 1.5) {
            return (140.0 * ax * ax - 379.0 * ax + 239.0) / 144.0;
        } else if (ax <= 2.5) {
            return -(24.0 * ax * ax - 113.0 * ax + 130.0) / 144.0;
        } else if (ax <= 3.5) {
            return (4.0 * ax * ax - 27.0 * ax + 45.0) / 144.0;
        }
        return select(0.0, -(2.0 * ax - 9.0) * (2.0 * ax - 9.0) / 1152.0, ax < 4.5);
    }
    // FILTER_WINDOWED_SINC
    if (ax >= params.lobes) {
        return 0.0;
    }
    return sinc(x) * window(x / params.lobes);
}

// ---- the gather ----

fn cell_spp(cx: i32, cy: i32) -> u32 {
    if (params.spp != 0u) {
        return params.spp;
    }
    let m = i32(params.margin);
    let x = clamp(cx + m, 0, i32(params.map_stride) - 1);
    let y = clamp(cy + m, 0, i32(params.map_rows) - 1);
    return spp_map[u32(y) * params.map_stride + u32(x)];
}

@compute @workgroup_size(8, 8, 1)
fn render(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.rows) {
        return;
    }
    let i = i32(gid.x);
    let j = i32(gid.y + params.row0);
    let idx = gid.y * params.width + gid.x;
    var acc = vec3<f32>(0.0);
    if ((params.flags & 1u) == 0u) {
        acc = accum[idx].xyz;
    }
    for (var cy = j + params.cy_lo; cy <= j + params.cy_hi; cy = cy + 1) {
        for (var cx = i + params.reach_lo; cx <= i + params.reach_hi; cx = cx + 1) {
            let n = cell_spp(cx, cy);
            let s_end = min(n, params.s1);
            var cell = vec3<f32>(0.0);
            for (var s = params.s0; s < s_end; s = s + 1u) {
                let m = sample_pos(cx, cy, s, n);
                let dx = f32((cx - i) * SUB + i32(m.x) - SUB / 2) * (1.0 / 8192.0);
                let dy = f32((cy - j) * SUB + i32(m.y) - SUB / 2) * (1.0 / 8192.0);
                let w = kernel(dx) * kernel(dy);
                if (w != 0.0) {
                    let r = phase_folded(cx * SUB + i32(m.x) - params.centre_x, cy * SUB + i32(m.y) - params.centre_y);
                    let z = 0.5 + 0.5 * sin_poly(2.0 * PI * r);
                    cell = cell + vec3<f32>(w, w * z, abs(w));
                }
            }
            // Each sample stands for 1/n of its cell.
            acc = acc + cell * (1.0 / f32(max(n, 1u)));
        }
    }
    accum[idx] = vec4<f32>(acc, 0.0);
    if ((params.flags & 2u) != 0u) {
        var p: f32;
        if (acc.x > GUARD_FRACTION * acc.z) {
            p = acc.y / acc.x;
        } else {
            atomicAdd(&stats[0], 1u);
            p = acc.y / params.norm2;
        }
        out[idx] = p;
    }
}

@compute @workgroup_size(64, 1, 1)
fn kernel_values(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width) {
        return;
    }
    out[gid.x] = kernel(bitcast<f32>(spp_map[gid.x]));
}
