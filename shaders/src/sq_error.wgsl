// sq_error.wgsl: the sum of squared differences of two f32 arrays, per workgroup.
// SPDX-License-Identifier: MIT OR Apache-2.0
// #generated
// Part of nyquist. CPU twin: src/cpu/error.rs (same loop order).
//
// Entry points (dispatch (groups, 1, 1); the host adds the `groups` partial
// sums, so an RMSE is sqrt(sum(partial) / n)):
//   entry sum_sq @workgroup_size(64, 1, 1)
//     partial[g] = sum over the elements i = g*64 + l + k*groups*64 (each lane
//     l of workgroup g strides through the arrays) of (a[i] - b[i])^2,
//     lanes added by a tree in workgroup memory
//
// Bindings (all group 0):
//   @group(0) @binding(0) var<uniform> params: Params
//   @group(0) @binding(1) var<storage, read> a: array<f32>
//   @group(0) @binding(2) var<storage, read> b: array<f32>
//   @group(0) @binding(3) var<storage, read_write> partial: array<f32>
//   a and b hold at least n elements; partial holds `groups` (several results
//   can share one buffer, each bound at its own 256-byte-aligned start).
//
// struct Params (uniform, 16 bytes):
//   offset 0 n: u32        elements compared
//   offset 4 groups: u32   workgroups dispatched (the stride is groups * 64)
//   offset 8 pad0: u32
//   offset 12 pad1: u32
//
// Accuracy: an f32 sum of n / (groups * 64) squares per lane, then 6 tree
// levels: relative error about (n / (groups * 64) + 6) * 2^-24. Each lane
// loops at most ceil(n / (groups * 64)) times: the host keeps that under
// lavapipe's 65535-iteration limit.

struct Params {
    n: u32,
    groups: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> a: array<f32>;
@group(0) @binding(2) var<storage, read> b: array<f32>;
@group(0) @binding(3) var<storage, read_write> partial: array<f32>;

var<workgroup> lanes: array<f32, 64>;

@compute @workgroup_size(64, 1, 1)
fn sum_sq(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) l: u32) {
    let stride = params.groups * 64u;
    var acc = 0.0;
    for (var i = wg.x * 64u + l; i < params.n; i += stride) {
        let d = a[i] - b[i];
        acc += d * d;
    }
    lanes[l] = acc;
    workgroupBarrier();
    for (var half = 32u; half > 0u; half >>= 1u) {
        if (l < half) {
            lanes[l] += lanes[l + half];
        }
        workgroupBarrier();
    }
    if (l == 0u) {
        partial[wg.x] = lanes[0];
    }
}
