// SPDX-License-Identifier: MIT OR Apache-2.0
// The WebGPU host of shaders/resample_texture.wgsl: a resize from a
// texture, an ImageBitmap or ImageData into an rgba8unorm texture, with
// tables from the planner (planner.js) and the overrides chosen as
// docs/embedding.md ("The self-contained route") says.

import SHADER from '../../shaders/resample_texture.wgsl';
import { resolveKernel, weightTable, gpuTables, gpuBlockTables, parseEdge } from './planner.js';
import { resolveOptions } from './options.js';

/** Workgroup width of every entry point of resample_texture.wgsl. */
const WG = 64;

/** EDGE's values: renormalise and zero keep their taps in range. */
const EDGE_CODE = { renormalise: 0, zero: 0, clamp: 1, reflect: 2, wrap: 3 };

/**
 * A resizer on one device: its shader module and pipelines, built once.
 * @param {GPUDevice} device
 * @returns {Resizer}
 */
export function createResizer(device) {
  return new Resizer(device);
}

/** Resizes images on one GPUDevice (see README, "In the browser"). */
export class Resizer {
  /** @param {GPUDevice} device */
  constructor(device) {
    this.device = device;
    this.module = device.createShaderModule({ label: 'resample_texture', code: SHADER });
    /** @type {Map<string, GPUComputePipeline>} */
    this.pipelines = new Map();
    // An intermediate band must fit one storage binding, and its rows one dispatch.
    this.maxMidBytes = Math.min(device.limits.maxStorageBufferBindingSize, device.limits.maxBufferSize);
    this.maxGroups = device.limits.maxComputeWorkgroupsPerDimension;
    /**
     * How an ImageBitmap goes up: 'copy' (copyExternalImageToTexture, a
     * GPU copy on real hardware) or 'frame' (its bytes through a
     * VideoFrame and writeTexture, which a CPU adapter, emulating that
     * copy, takes far faster: docs/performance.md). 'auto' picks 'frame'
     * on CPU adapters.
     * @type {'auto' | 'copy' | 'frame'}
     */
    this.bitmapUpload = 'auto';
    /**
     * The horizontal pass: 'block' (`horizontal4`, four outputs an
     * invocation over their common span, where every block has a pixel all
     * its outputs read), or 'plain' (`horizontal`). 'auto' is 'block'
     * wherever it applies (docs/performance.md).
     * @type {'auto' | 'plain' | 'block'}
     */
    this.horizontalKernel = 'auto';
  }

  /** The pipeline of one entry point under one set of overrides. */
  pipeline(entry, constants) {
    const key = entry + JSON.stringify(constants);
    let p = this.pipelines.get(key);
    if (!p) {
      p = this.device.createComputePipeline({
        label: entry,
        layout: 'auto',
        compute: { module: this.module, entryPoint: entry, constants },
      });
      this.pipelines.set(key, p);
    }
    return p;
  }

  /**
   * Resizes `source` as `nyquist resize` does with the same options.
   * @param {ImageBitmap|ImageData|GPUTexture|HTMLCanvasElement|OffscreenCanvas|HTMLImageElement} source
   * @param {import('./index.js').ResizeOptions} options
   * @returns {Promise<ResizeResult>}
   */
  async resize(source, options = {}) {
    const size = sourceSize(source);
    const o = resolveOptions(options, size);
    const kernel = resolveKernel(o.filter, o.params);
    const edge = parseEdge(o.edge);
    const linear = o.light === 'linear';
    const [dw, dh] = o.size;
    const most = this.device.limits.maxTextureDimension2D;
    for (const [what, [w, h]] of [['the source', size], ['the output', o.size]]) {
      if (w > most || h > most) {
        throw new Error(`${what} is ${w}x${h}, past this device's texture limit of ${most} a side`);
      }
    }
    const [cx, cy, cw, ch] = o.crop;
    const axes = [
      { n_in: size[0], n_out: dw, crop_start: cx, crop_len: cw, shift: o.shift[0] },
      { n_in: size[1], n_out: dh, crop_start: cy, crop_len: ch, shift: o.shift[1] },
    ];
    // An axis on the input's grid is copied (one box tap), as the CLI does.
    const [th, tv] = axes.map((a, i) => {
      try {
        return weightTable(isCopy(a) ? resolveKernel('box', {}) : kernel, a, edge);
      } catch (e) {
        throw new Error(`${i === 0 ? 'horizontal' : 'vertical'} axis: ${e.message}`);
      }
    });
    const constants = {
      EDGE: EDGE_CODE[edge],
      PREMULTIPLY: o.alpha === 'premultiply' ? 1 : 0,
      // Every row of a table sums to 1 but under zero edges.
      REFERENCE: edge === 'zero' ? 0 : 1,
    };
    // Device errors surface here, in words, rather than as a blank result.
    const d = this.device;
    d.pushErrorScope('out-of-memory');
    d.pushErrorScope('validation');
    let dst;
    try {
      const src = await this.upload(source, size, linear);
      dst = d.createTexture({
        label: 'nyquist output',
        size: [dw, dh],
        format: 'rgba8unorm',
        usage:
          GPUTextureUsage.STORAGE_BINDING |
          GPUTextureUsage.TEXTURE_BINDING |
          GPUTextureUsage.COPY_SRC |
          GPUTextureUsage.COPY_DST,
      });
      const encoder = d.createCommandEncoder({ label: 'nyquist resize' });
      this.encode(encoder, src.texture, dst, [th, tv], constants, linear);
      d.queue.submit([encoder.finish()]);
      if (src.owned) src.texture.destroy();
    } finally {
      const invalid = await d.popErrorScope();
      const memory = await d.popErrorScope();
      if (invalid || memory) {
        dst?.destroy();
        throw new Error(`WebGPU refused the resize: ${(invalid ?? memory).message}`);
      }
    }
    return new ResizeResult(this.device, dst, dw, dh);
  }

  /**
   * Records the two passes of every band into `encoder`.
   * @param {GPUCommandEncoder} encoder
   */
  encode(encoder, srcTexture, dst, [th, tv], constants, encodeSrgb) {
    const d = this.device;
    const dw = th.rows.length;
    const dh = tv.rows.length;
    const bands = this.bands(tv, dw);
    const maxMid = Math.max(...bands.map((b) => b.midRows));
    const mid = d.createBuffer({ label: 'nyquist mid', size: align4(maxMid * dw * 16), usage: GPUBufferUsage.STORAGE });
    const storage = (data) => {
      const b = d.createBuffer({ size: align4(Math.max(data.byteLength, 16)), usage: GPUBufferUsage.STORAGE, mappedAtCreation: true });
      new data.constructor(b.getMappedRange()).set(data);
      b.unmap();
      return b;
    };
    const blocks = this.horizontalKernel === 'plain' ? null : gpuBlockTables(th, constants.REFERENCE === 1);
    if (this.horizontalKernel === 'block' && !blocks) {
      throw new Error('horizontalKernel block: some block of four outputs shares no input pixel; use auto');
    }
    const [gh, gv] = [blocks ?? gpuTables(th), gpuTables(tv)];
    const tapsH = storage(gh.taps);
    const weightsH = storage(gh.weights);
    const tapsV = storage(gv.taps);
    const weightsV = storage(gv.weights);
    const hConstants = { EDGE: constants.EDGE, PREMULTIPLY: constants.PREMULTIPLY, REFERENCE: constants.REFERENCE };
    const h = this.pipeline(blocks ? 'horizontal4' : 'horizontal', hConstants);
    const hGroups = Math.ceil((blocks ? Math.ceil(dw / 4) : dw) / WG);
    const v = this.pipeline('vertical_rgba8unorm', { ...constants, ENCODE: encodeSrgb ? 1 : 0 });
    const srcView = srcTexture.createView();
    const dstView = dst.createView();
    const [sw, sh] = [srcTexture.width, srcTexture.height];
    for (const band of bands) {
      const params = new ArrayBuffer(32);
      const u = new Uint32Array(params);
      u.set([sw, sh, dw, dh, band.r0, band.r1 - band.r0]);
      new Int32Array(params)[6] = band.v0;
      u[7] = band.midRows;
      const ub = d.createBuffer({ size: 32, usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
      d.queue.writeBuffer(ub, 0, params);
      const entries = (list) => list.map(([binding, resource]) => ({ binding, resource }));
      const hb = d.createBindGroup({
        layout: h.getBindGroupLayout(0),
        entries: entries([
          [0, { buffer: ub }],
          [1, { buffer: tapsH }],
          [blocks ? 10 : 2, { buffer: weightsH }],
          [5, srcView],
          [6, { buffer: mid }],
        ]),
      });
      const vb = d.createBindGroup({
        layout: v.getBindGroupLayout(0),
        entries: entries([
          [0, { buffer: ub }],
          [3, { buffer: tapsV }],
          [4, { buffer: weightsV }],
          [6, { buffer: mid }],
          [7, dstView],
        ]),
      });
      for (const [pipe, bind, groups, rows] of [
        [h, hb, hGroups, band.midRows],
        [v, vb, Math.ceil(dw / WG), band.r1 - band.r0],
      ]) {
        const pass = encoder.beginComputePass();
        pass.setPipeline(pipe);
        pass.setBindGroup(0, bind);
        pass.dispatchWorkgroups(groups, rows, 1);
        pass.end();
      }
    }
  }

  /**
   * Output rows in bands whose intermediate (the source rows their
   * vertical taps read, horizontally resampled) fits one binding and whose
   * rows fit one dispatch: each band as large as that allows.
   */
  bands(tv, dw) {
    const maxRows = Math.min(Math.floor(this.maxMidBytes / (16 * dw)), this.maxGroups);
    const dh = tv.rows.length;
    const midRows = (r0, r1) => {
      const [lo, hi] = span(tv, r0, r1);
      return { v0: lo, midRows: Math.max(hi - lo, 1) };
    };
    const fits = (r0, r1) => midRows(r0, r1).midRows <= maxRows && r1 - r0 <= this.maxGroups;
    const out = [];
    let r0 = 0;
    while (r0 < dh) {
      let r1 = r0 + 1;
      if (!fits(r0, r1)) {
        throw new Error('one output row needs more source rows than one storage binding holds');
      }
      let step = 1;
      while (r1 < dh && fits(r0, Math.min(r1 + step, dh))) {
        r1 = Math.min(r1 + step, dh);
        step *= 2;
      }
      while (step > 1) {
        step = Math.floor(step / 2);
        if (r1 < dh && fits(r0, Math.min(r1 + step, dh))) r1 = Math.min(r1 + step, dh);
      }
      out.push({ r0, r1, ...midRows(r0, r1) });
      r0 = r1;
    }
    return out;
  }

  /** Whether an ImageBitmap goes up through a VideoFrame (see `bitmapUpload`). */
  framesUpload() {
    if (this.bitmapUpload !== 'auto') return this.bitmapUpload === 'frame';
    return typeof VideoFrame !== 'undefined' && isCpuAdapter(this.device);
  }

  /**
   * The source as a texture the shader samples: rgba8unorm-srgb for linear
   * light (the texture unit decodes), rgba8unorm for stored values; a
   * float texture as it is.
   * @returns {{texture: GPUTexture, owned: boolean}}
   */
  async upload(source, [w, h], linear) {
    const d = this.device;
    const format = linear ? 'rgba8unorm-srgb' : 'rgba8unorm';
    const make = (f = format) =>
      d.createTexture({
        label: 'nyquist source',
        size: [w, h],
        format: f,
        usage: GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST | GPUTextureUsage.RENDER_ATTACHMENT,
      });
    if (typeof GPUTexture !== 'undefined' && source instanceof GPUTexture) {
      if (!(source.usage & GPUTextureUsage.TEXTURE_BINDING)) {
        throw new Error('source texture: it needs TEXTURE_BINDING usage to be read');
      }
      if (source.format === format || source.format.endsWith('float')) {
        return { texture: source, owned: false };
      }
      if (source.format !== 'rgba8unorm' && source.format !== 'rgba8unorm-srgb') {
        throw new Error(`source texture format ${source.format}: expected rgba8unorm, rgba8unorm-srgb, rgba16float or rgba32float`);
      }
      // The other sRGB-ness: a copy reinterprets the same bytes.
      if (!(source.usage & GPUTextureUsage.COPY_SRC)) {
        throw new Error(
          `source texture: a ${source.format} texture needs COPY_SRC usage for ${linear ? 'linear' : 'stored'} light (or give it as ${format})`,
        );
      }
      const t = make();
      const e = d.createCommandEncoder();
      e.copyTextureToTexture({ texture: source }, { texture: t }, [w, h]);
      d.queue.submit([e.finish()]);
      return { texture: t, owned: true };
    }
    if (typeof ImageBitmap !== 'undefined' && source instanceof ImageBitmap && this.framesUpload()) {
      const t = await frameUpload(d, source, [w, h], linear, make);
      if (t) return { texture: t, owned: true };
    }
    const t = make();
    if (typeof ImageData !== 'undefined' && source instanceof ImageData) {
      d.queue.writeTexture({ texture: t }, source.data, { bytesPerRow: 4 * w }, [w, h]);
    } else {
      // Stored values as they are: no premultiplication, no colour conversion.
      d.queue.copyExternalImageToTexture({ source }, { texture: t, premultipliedAlpha: false }, [w, h]);
    }
    return { texture: t, owned: true };
  }
}

/** Whether the device runs on the CPU (SwiftShader, llvmpipe), where GPU copies are emulated. */
function isCpuAdapter(device) {
  const info = device.adapterInfo;
  if (!info) return false;
  return Boolean(info.isFallbackAdapter) || /swiftshader|llvmpipe|lavapipe/i.test(`${info.architecture} ${info.description} ${info.device}`);
}

/** VideoFrame pixel formats whose bytes a texture of this format holds as they are. */
const FRAME_FORMATS = { RGBA: 'rgba8unorm', RGBX: 'rgba8unorm', BGRA: 'bgra8unorm', BGRX: 'bgra8unorm' };

/**
 * An ImageBitmap's bytes, exactly (straight alpha), through a VideoFrame
 * and writeTexture; null where the frame's format is not 8-bit RGB.
 */
async function frameUpload(d, bitmap, [w, h], linear, make) {
  const frame = new VideoFrame(bitmap, { timestamp: 0, alpha: 'keep' });
  try {
    const base = FRAME_FORMATS[frame.format];
    if (!base) return null;
    const bytes = new Uint8Array(frame.allocationSize());
    const [plane] = await frame.copyTo(bytes);
    if (frame.format.endsWith('X')) {
      // The fourth byte is padding: opaque.
      for (let i = plane.offset + 3; i < bytes.length; i += 4) bytes[i] = 255;
    }
    const t = make(linear ? `${base}-srgb` : base);
    d.queue.writeTexture({ texture: t }, bytes, { offset: plane.offset, bytesPerRow: plane.stride }, [w, h]);
    return t;
  } finally {
    frame.close();
  }
}

/** A finished resize: the texture, and its pixels on request. */
export class ResizeResult {
  constructor(device, texture, width, height) {
    this.device = device;
    /** An rgba8unorm texture of stored values (sRGB codes, straight alpha). */
    this.texture = texture;
    this.width = width;
    this.height = height;
  }

  /** The pixels, read back: RGBA8, straight alpha, as `nyquist resize` writes them. */
  async toImageData() {
    const { width: w, height: h } = this;
    const stride = Math.ceil((w * 4) / 256) * 256;
    const buf = this.device.createBuffer({ size: stride * h, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
    const e = this.device.createCommandEncoder();
    e.copyTextureToBuffer({ texture: this.texture }, { buffer: buf, bytesPerRow: stride }, [w, h]);
    this.device.queue.submit([e.finish()]);
    await buf.mapAsync(GPUMapMode.READ);
    const mapped = new Uint8Array(buf.getMappedRange());
    const out = new Uint8ClampedArray(w * h * 4);
    for (let y = 0; y < h; y++) out.set(mapped.subarray(y * stride, y * stride + w * 4), y * w * 4);
    buf.unmap();
    buf.destroy();
    return new ImageData(out, w, h);
  }

  /** The pixels as an image file (PNG by default), for a download. */
  async toBlob(type = 'image/png') {
    const img = await this.toImageData();
    const canvas = new OffscreenCanvas(img.width, img.height);
    canvas.getContext('2d').putImageData(img, 0, 0);
    return canvas.convertToBlob({ type });
  }
}

/** The size of any source the resizer takes. */
function sourceSize(s) {
  const w = s.width ?? s.naturalWidth ?? s.displayWidth;
  const h = s.height ?? s.naturalHeight ?? s.displayHeight;
  if (!(w >= 1 && h >= 1)) {
    throw new Error('source: expected an ImageBitmap, ImageData, GPUTexture, canvas or image with a size');
  }
  return [w, h];
}

/** Whether an axis samples its input's grid one to one (the CLI copies it). */
function isCopy(a) {
  const start = a.crop_start + a.shift;
  return a.crop_len === a.n_out && start === Math.trunc(start);
}

/** The input rows [lo, hi) that rows r0..r1 of a table read (before edge mapping). */
function span(t, r0, r1) {
  let lo = Infinity;
  let hi = -Infinity;
  for (let i = r0; i < r1; i++) {
    const r = t.rows[i];
    if (r.count > 0) {
      lo = Math.min(lo, r.first);
      hi = Math.max(hi, r.first + r.count);
    }
  }
  return lo > hi ? [0, 0] : [lo, hi];
}

function align4(n) {
  return Math.ceil(n / 4) * 4;
}
