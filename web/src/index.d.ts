// SPDX-License-Identifier: MIT OR Apache-2.0
// Types of nyquist-webgpu (the package is plain JavaScript; these describe it).

/** What resize() reads: stored RGBA8 values, straight alpha, or a texture. */
export type Source = ImageBitmap | ImageData | GPUTexture | HTMLCanvasElement | OffscreenCanvas | HTMLImageElement;

/** The options of `nyquist resize`, by the keyword names Python uses; every one optional but a size. */
export interface ResizeOptions {
  /** Output width; alone, the height follows the aspect ratio. */
  width?: number;
  /** Output height; alone, the width follows the aspect ratio. */
  height?: number;
  /** Scale factor: each side becomes max(1, round(side × scale)). */
  scale?: number;
  /** A filter or preset name, as `nyquist filters` lists them (default mitchell; no ewa-* polar filters). */
  filter?: string;
  /** Cubic B and C. */
  b?: number;
  c?: number;
  /** Keys' a (B = 0, C = −a). */
  a?: number;
  /** Sinc lobes (1 to 64). */
  lobes?: number;
  /** The window of `windowed`: lanczos, hann, hamming, blackman, kaiser, welch, jinc. */
  window?: string;
  /** Kaiser β. */
  beta?: number;
  /** Gaussian σ. */
  sigma?: number;
  /** Kernel shaping, libplacebo's meaning: blur widens, taper flattens the top, clamp cuts negative lobes. */
  blur?: number;
  taper?: number;
  clamp?: number;
  /** What pixels outside the input read (default renormalise). */
  edge?: 'renormalise' | 'renormalize' | 'clamp' | 'reflect' | 'mirror' | 'wrap' | 'periodic' | 'zero';
  /** linear: decode sRGB first (the default); stored (or srgb): filter the stored values. */
  light?: 'linear' | 'stored' | 'srgb';
  /** premultiply: alpha is coverage (the default); separate (or none): every channel alone. */
  alpha?: 'premultiply' | 'separate' | 'none';
  /** Source window [x, y, w, h] in input pixels (fractions allowed). */
  crop?: [number, number, number, number];
  /** Sub-pixel shift [dx, dy] of the output grid, in input pixels. */
  shift?: [number, number];
}

/** A finished resize. */
export class ResizeResult {
  /** rgba8unorm, stored values (sRGB codes), straight alpha; usable as a texture or storage binding. */
  readonly texture: GPUTexture;
  readonly width: number;
  readonly height: number;
  /** The pixels, as `nyquist resize` writes them. */
  toImageData(): Promise<ImageData>;
  /** An image file of them, PNG by default. */
  toBlob(type?: string): Promise<Blob>;
}

/** Resizes on one device; build it once and reuse it (pipelines are cached). */
export class Resizer {
  constructor(device: GPUDevice);
  readonly device: GPUDevice;
  /** The largest intermediate band, in bytes: the device's storage binding limit. */
  maxMidBytes: number;
  resize(source: Source, options: ResizeOptions): Promise<ResizeResult>;
}

export function createResizer(device: GPUDevice): Resizer;

/** A device at WebGPU's default limits plus the adapter's largest storage binding (or default limits only). */
export function requestDevice(opts?: { defaultLimits?: boolean; powerPreference?: GPUPowerPreference }): Promise<GPUDevice>;

/** A kernel: K(x), its support and whether it widens when shrinking. */
export interface Kernel {
  readonly name: string;
  readonly label: string;
  readonly support: number;
  readonly widens: boolean;
  eval(x: number): number;
}

/** The kernel a name and parameters give; throws the CLI's words for bad ones. */
export function resolveKernel(name?: string | null, params?: Partial<Pick<ResizeOptions, 'b' | 'c' | 'a' | 'lobes' | 'window' | 'beta' | 'sigma' | 'blur' | 'taper' | 'clamp'>>): Kernel;

/** One axis of a job. */
export interface Axis {
  n_in: number;
  n_out: number;
  crop_start?: number;
  crop_len?: number;
  shift?: number;
}

/** One output pixel's taps: weights[offset .. offset + count] at inputs first .. first + count. */
export interface TapRow {
  first: number;
  count: number;
  offset: number;
}

/** An axis's f64 weights, as nyquist's Rust WeightTable::new builds them. */
export interface WeightTable {
  rows: TapRow[];
  weights: Float64Array;
  n_in: number;
  edge: string;
}

export function weightTable(kernel: Kernel, axis: Axis, edge?: string): WeightTable;

/** The table in the shaders' layout: vec4<u32> (first as i32 bits, count, offset, 0) per row, f32 weights. */
export function gpuTables(table: WeightTable): { taps: Uint32Array; weights: Float32Array };

/** Every filter and preset the package takes. */
export function filters(): { name: string; aliases: string[]; params: string; about: string }[];

export const EDGES: readonly string[];
export function parseEdge(name: string): string;

/** The options with their defaults and the output size, for a source of [w, h] pixels. */
export function resolveOptions(options: ResizeOptions, source: [number, number]): unknown;
export function outputSize(options: Pick<ResizeOptions, 'width' | 'height' | 'scale'>, window: [number, number], moved: boolean): [number, number];

/** The zone plate through a cubic (b, c) pixel filter, rendered by zoneplate.wgsl; grey values row by row. */
export function renderZonePlate(
  device: GPUDevice,
  o: { width: number; height: number; b?: number; c?: number; spp?: number; k?: number; seed?: number },
): Promise<Float32Array>;
