// SPDX-License-Identifier: MIT OR Apache-2.0
// The host of shaders/zoneplate.wgsl for the page: the zone plate
// z = 1/2 + 1/2 sin(k r^2) rendered through a cubic (B, C) pixel filter,
// jittered samples, the exact phase from k's binary value.

import SHADER from '../../shaders/zoneplate.wgsl';

/** round(2^120 / (2 pi)), as src/zoneplate/mod.rs holds it. */
const INV_TWO_PI_2_120 = 0x28be60db9391054a7f09d5f47d4d37n;
/** Fixed-point sub-pixel steps per pixel (SUB). */
const SUB = 8192;
const FILTER_CUBIC = 2;
const PATTERN_JITTER = 1;

/**
 * T = round(k / (2 pi) * 2^70) mod 2^96 from k's exact binary value, as
 * three little-endian u32 limbs (the shader's t0, t1, t2).
 * @param {number} k
 */
export function phaseRateLimbs(k) {
  const view = new DataView(new ArrayBuffer(8));
  view.setFloat64(0, k);
  const bits = view.getBigUint64(0);
  const exp = Number((bits >> 52n) & 0x7ffn);
  const frac = bits & ((1n << 52n) - 1n);
  const [m, e] = exp === 0 ? [frac, -1074] : [frac | (1n << 52n), exp - 1075];
  const v = m * INV_TWO_PI_2_120;
  const s = e - 50;
  const mask = (1n << 96n) - 1n;
  let t;
  if (s >= 0) t = s >= 96 ? 0n : (v << BigInt(s)) & mask;
  else t = ((v + (1n << BigInt(-s - 1))) >> BigInt(-s)) & mask;
  return [Number(t & 0xffffffffn), Number((t >> 32n) & 0xffffffffn), Number((t >> 64n) & 0xffffffffn)];
}

const modules = new WeakMap();

function pipelineFor(device) {
  let p = modules.get(device);
  if (!p) {
    const module = device.createShaderModule({ label: 'zoneplate', code: SHADER });
    p = device.createComputePipeline({
      label: 'zoneplate render',
      layout: 'auto',
      compute: { module, entryPoint: 'render', constants: { FILTER: FILTER_CUBIC, PATTERN: PATTERN_JITTER } },
    });
    modules.set(device, p);
  }
  return p;
}

/**
 * Renders a `width × height` zone plate through the cubic (b, c) pixel
 * filter with `spp` jittered samples per pixel; the grey values come back.
 * @param {GPUDevice} device
 * @param {{width: number, height: number, b?: number, c?: number, spp?: number, k?: number, seed?: number}} o
 * @returns {Promise<Float32Array>}
 */
export async function renderZonePlate(device, { width, height, b = 1 / 3, c = 1 / 3, spp = 4, k, seed = 1 }) {
  for (const [name, v] of [['b', b], ['c', c]]) {
    if (!(typeof v === 'number' && Number.isFinite(v) && v >= -10 && v <= 10)) {
      throw new Error(`filter parameter ${name} = ${v} is out of range: expected a finite number from -10 to 10`);
    }
  }
  if (!(Number.isInteger(width) && Number.isInteger(height) && width >= 1 && height >= 1 && width * height <= 1 << 22)) {
    throw new Error(`the zone plate must be 1 to 4 Mpixels with whole sides, got ${width}x${height}`);
  }
  const rate = k ?? Math.PI / Math.min(width, height);
  const support = 2; // every cubic's
  const lo = Math.floor(0.5 - support);
  const hi = Math.ceil(0.5 + support) - 1;
  const params = new ArrayBuffer(128);
  const u = new Uint32Array(params);
  const i = new Int32Array(params);
  const f = new Float32Array(params);
  const [t0, t1, t2] = phaseRateLimbs(rate);
  u.set([width, height, 0, height]);
  i[4] = Math.round((width / 2) * SUB);
  i[5] = Math.round((height / 2) * SUB);
  u.set([t0, t1, t2, seed, spp, 0, 1, 1], 6);
  i[14] = lo;
  i[15] = hi;
  f.set([b, c, 0.5, 3, 0, support, 1, 1], 16); // b, c, sigma, lobes, beta, support, norm2 (∫K = 1), i0_beta
  i[24] = lo;
  i[25] = hi;
  u.set([0, spp, 3], 26); // samples 0..spp, first and last chunk
  const d = device;
  const buffer = (size, usage) => d.createBuffer({ size, usage });
  const ub = buffer(128, GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST);
  d.queue.writeBuffer(ub, 0, params);
  const map = buffer(16, GPUBufferUsage.STORAGE);
  const out = buffer(width * height * 4, GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_SRC);
  const stats = buffer(16, GPUBufferUsage.STORAGE);
  const accum = buffer(width * height * 16, GPUBufferUsage.STORAGE);
  const read = buffer(width * height * 4, GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ);
  const pipeline = pipelineFor(d);
  const bind = d.createBindGroup({
    layout: pipeline.getBindGroupLayout(0),
    entries: [ub, map, out, stats, accum].map((buf, binding) => ({ binding, resource: { buffer: buf } })),
  });
  const e = d.createCommandEncoder();
  const pass = e.beginComputePass();
  pass.setPipeline(pipeline);
  pass.setBindGroup(0, bind);
  pass.dispatchWorkgroups(Math.ceil(width / 8), Math.ceil(height / 8), 1);
  pass.end();
  e.copyBufferToBuffer(out, 0, read, 0, width * height * 4);
  d.queue.submit([e.finish()]);
  await read.mapAsync(GPUMapMode.READ);
  const grey = new Float32Array(read.getMappedRange().slice(0));
  read.unmap();
  for (const buf of [ub, map, out, stats, accum, read]) buf.destroy();
  return grey;
}
