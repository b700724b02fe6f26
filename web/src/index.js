// SPDX-License-Identifier: MIT OR Apache-2.0
// nyquist-webgpu: nyquist's separable resampling on WebGPU, from the
// exported WGSL and tables planned in JavaScript (no Rust, no wasm).

export { createResizer, Resizer, ResizeResult } from './resizer.js';
export { resolveKernel, weightTable, gpuTables, filters, EDGES, parseEdge } from './planner.js';
export { resolveOptions, outputSize } from './options.js';
export { renderZonePlate } from './zoneplate.js';

/**
 * A device for the resizer: WebGPU's default limits, plus the largest
 * storage binding the adapter offers (fewer, larger bands), unless
 * `defaultLimits` is set.
 * @param {{defaultLimits?: boolean, powerPreference?: GPUPowerPreference}} [opts]
 * @returns {Promise<GPUDevice>}
 */
export async function requestDevice(opts = {}) {
  if (typeof navigator === 'undefined' || !navigator.gpu) {
    throw new Error('this browser has no WebGPU (navigator.gpu is missing): try a recent Chrome or Edge, or Firefox or Safari with WebGPU enabled');
  }
  const adapter = await navigator.gpu.requestAdapter({ powerPreference: opts.powerPreference });
  if (!adapter) throw new Error('WebGPU found no adapter on this machine');
  const requiredLimits = opts.defaultLimits
    ? {}
    : {
        maxStorageBufferBindingSize: adapter.limits.maxStorageBufferBindingSize,
        maxBufferSize: adapter.limits.maxBufferSize,
      };
  return adapter.requestDevice({ requiredLimits });
}
