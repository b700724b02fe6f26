// SPDX-License-Identifier: MIT OR Apache-2.0
// planner.js: nyquist's weight tables for one axis (src/weights.rs) and
// their packing for the shaders (src/gpu/texture.rs), so that a browser
// builds the very f64 tables the Rust code builds and uploads them in the
// layout shaders/resample_texture.wgsl reads. The kernels, names and
// presets live in filters.js; what callers need is re-exported here.

import { resolveKernel, rustF64 } from './filters.js';

export {
  resolveKernel,
  filters,
  WINDOWS,
  POLAR_REFUSED,
  sinPi,
  cosPi,
  sinc,
  jinc,
  jincZero,
  besselI0Scaled,
  besselJ0,
  besselJ1,
} from './filters.js';

/** Weights below this (after normalisation) are trimmed as zero. */
export const ZERO_WEIGHT = 1e-12;
/** A row whose sum is at most this share of its L1 norm falls back to the nearest pixel. */
export const GUARD_RATIO = 1e-6;
/** Upper bound on the taps of one row. */
export const MAX_TAPS_PER_ROW = 2 ** 24;
/** Upper bound on the weights of one table. */
export const MAX_TABLE_WEIGHTS = 2 ** 26;

// ---------------------------------------------------------------------------
// Edge modes (EdgeMode).

/** The edge mode names, in CLI order (Rust's `EdgeMode::name`). */
export const EDGES = Object.freeze(['renormalise', 'clamp', 'reflect', 'wrap', 'zero']);

const EDGE_SPELLINGS = {
  renormalise: 'renormalise', renormalize: 'renormalise', clamp: 'clamp', reflect: 'reflect',
  mirror: 'reflect', wrap: 'wrap', periodic: 'wrap', zero: 'zero',
};

/**
 * The edge mode `name` spells (case-insensitive; `renormalize`, `mirror`
 * and `periodic` too, as EdgeMode::parse), as its canonical name.
 * Throws an Error in the words the Python binding uses.
 * @param {string} name
 * @returns {'renormalise' | 'clamp' | 'reflect' | 'wrap' | 'zero'}
 */
export function parseEdge(name) {
  const key = typeof name === 'string' ? name.replace(/[A-Z]/g, (c) => c.toLowerCase()) : undefined;
  const edge = key !== undefined && Object.hasOwn(EDGE_SPELLINGS, key) ? EDGE_SPELLINGS[key] : undefined;
  if (edge === undefined) {
    throw new Error(`edge must be renormalise, clamp, reflect, wrap or zero, got '${String(name)}'`);
  }
  return edge;
}

/**
 * The shaders' `EDGE` override for an edge mode: 0 where the tables keep
 * every index in range (renormalise, zero), 1 clamp, 2 reflect, 3 wrap.
 * @param {string} edge
 * @returns {0 | 1 | 2 | 3}
 */
export function edgeCode(edge) {
  return { renormalise: 0, zero: 0, clamp: 1, reflect: 2, wrap: 3 }[parseEdge(edge)];
}

/**
 * The index an outside tap `j` reads on an axis of `n ≥ 1` pixels
 * (EdgeMode::map; the shaders' map_edge does the same).
 * @param {string} edge
 * @param {number} j
 * @param {number} n
 * @returns {number}
 */
export function mapEdge(edge, j, n) {
  const mod = (a, m) => ((a % m) + m) % m;
  switch (parseEdge(edge)) {
    case 'clamp': return Math.min(Math.max(j, 0), n - 1);
    case 'reflect': {
      const m = mod(j, 2 * n);
      return m >= n ? 2 * n - 1 - m : m;
    }
    case 'wrap': return mod(j, n);
    default: return j;
  }
}

// ---------------------------------------------------------------------------
// The table (WeightTable::new).

/** An integer as Rust prints a usize: exact, however large. */
const count = (v) => (v >= 2 ** 64 ? '18446744073709551615' : BigInt(v).toString());

/** A length checked to be a usize. */
function length(key, v) {
  if (!Number.isSafeInteger(v) || v < 0) throw new Error(`${key} must be a non-negative integer, got ${String(v)}`);
  return v;
}

/** A coordinate checked to be a number (non-finite ones fail BadWindow). */
function coordinate(key, v) {
  if (typeof v !== 'number') throw new Error(`${key} must be a number, got ${String(v)}`);
  return v;
}

/** The axis with its defaults, checked as AxisSpec and WeightTable::new check it. */
function axisSpec(axis) {
  const n_in = length('n_in', axis.n_in);
  const n_out = length('n_out', axis.n_out);
  const start = coordinate('crop_start', axis.crop_start ?? 0);
  const len = coordinate('crop_len', axis.crop_len ?? n_in);
  const shift = coordinate('shift', axis.shift ?? 0);
  if (n_in === 0 || n_out === 0) throw new Error(`axis length must be at least 1 (input ${n_in}, output ${n_out})`);
  if (!(Number.isFinite(start) && Number.isFinite(len) && Number.isFinite(shift)) || len <= 0.0) {
    throw new Error('crop/shift must be finite with a positive length '
      + `(start ${rustF64(start)}, length ${rustF64(len)}, shift ${rustF64(shift)})`);
  }
  const ratio = len / n_out;
  return { n_in, n_out, ratio, centre: (i) => start + shift + (i + 0.5) * ratio };
}

/** Refuses a table whose rows or whole would be too large, before building it. */
function checkSize(reach, axis, edge) {
  const maxTaps = Math.ceil(2.0 * reach) + 2;
  if (maxTaps > MAX_TAPS_PER_ROW) {
    throw new Error(`a row would need ${count(maxTaps)} taps (limit ${MAX_TAPS_PER_ROW}): `
      + 'the downscale ratio is too large for this filter');
  }
  const perRow = edge === 'renormalise' ? Math.min(maxTaps, axis.n_in) : maxTaps;
  if (perRow * axis.n_out > MAX_TABLE_WEIGHTS * 2) throw tooLarge(perRow * axis.n_out);
}

/** The TableTooLarge error. */
function tooLarge(weights) {
  return new Error(`the weight table would hold ${count(weights)} weights (limit ${MAX_TABLE_WEIGHTS}): `
    + 'too many output pixels for this kernel width');
}

/** The raw kernel weights of taps lo..=hi around centre c, with their sum and L1 norm. */
function rawRow(kernel, lo, hi, c, s) {
  const raw = [];
  let sum = 0.0;
  let l1 = 0.0;
  for (let j = lo; j <= hi; j++) {
    const w = kernel.eval((j + 0.5 - c) / s);
    raw.push(w);
    sum += w;
    l1 += Math.abs(w);
  }
  return { raw, sum, l1 };
}

/** The row of a near-zero or negative sum: the nearest pixel, through the edge mode. */
function guardRow(nearest, n, edge, offset) {
  const clamped = Math.min(Math.max(nearest, 0), n - 1);
  if (edge === 'renormalise') return { first: clamped, count: 1, offset };
  if (edge === 'zero' && !(nearest >= 0 && nearest < n)) return { first: clamped, count: 0, offset };
  return { first: nearest, count: 1, offset };
}

/** The anti-ringing entry of a row whose sample point has `left` on its left. */
function ringTap(r, left) {
  if (r.count < 2) return 0;
  return Math.min(Math.max(left - r.first, 0), r.count - 2) + 1;
}

/**
 * @typedef {object} WeightTable
 * @property {{first: number, count: number, offset: number}[]} rows  one per output pixel
 * @property {Float64Array} weights  packed row after row
 * @property {number} n_in
 * @property {string} edge
 * @property {number[]} guarded_rows  rows whose sum was near zero (nearest pixel instead)
 * @property {number[]} outside_rows  rows (renormalise) whose support held no input pixel
 * @property {number[]} ring_taps     per row, where anti-ringing looks (empty where no row rings)
 */

/**
 * The weight table of `kernel` over one axis, as Rust's WeightTable::new
 * builds it (same taps, same f64 weights): output i has centre
 * crop_start + shift + (i + ½)·crop_len/n_out, the kernel widens by
 * max(crop_len/n_out, 1), rows are normalised, near-zero ends trimmed.
 * @param {import('./filters.js').Kernel} kernel  from resolveKernel
 * @param {{n_in: number, n_out: number, crop_start?: number, crop_len?: number, shift?: number}} axis
 * @param {string} [edge]  an edge mode name (default renormalise)
 * @returns {WeightTable}
 */
export function weightTable(kernel, axis, edge = 'renormalise') {
  edge = parseEdge(edge);
  const spec = axisSpec(axis);
  const n = spec.n_in;
  const s = kernel.widens ? Math.max(spec.ratio, 1.0) : 1.0;
  const reach = kernel.support * s;
  checkSize(reach, spec, edge);
  const rows = [];
  const weights = [];
  const guarded_rows = [];
  const outside_rows = [];
  const left = [];
  for (let i = 0; i < spec.n_out; i++) {
    const c = spec.centre(i);
    left.push(Math.floor(c - 0.5));
    let lo = Math.ceil(c - 0.5 - reach);
    let hi = Math.ceil(c - 0.5 + reach) - 1;
    if (edge === 'renormalise') {
      lo = Math.max(lo, 0);
      hi = Math.min(hi, n - 1);
    }
    let { raw, sum, l1 } = rawRow(kernel, lo, hi, c, s);
    let first = lo;
    if (edge === 'zero') {
      // The outside taps stay in the sum (they read 0) but are dropped.
      const skip = Math.min(Math.max(-lo, 0), raw.length);
      const keepEnd = Math.max(Math.min(Math.max(n - lo, 0), raw.length), skip);
      raw = raw.slice(skip, keepEnd);
      first = lo + skip;
    }
    if (l1 === 0.0 && edge === 'renormalise') {
      outside_rows.push(i);
      rows.push({ first: Math.min(Math.max(Math.floor(c), 0), n - 1), count: 1, offset: weights.length });
      weights.push(1.0);
      continue;
    }
    if (!(Math.abs(sum) > GUARD_RATIO * l1 && sum > 0.0)) {
      guarded_rows.push(i);
      const row = guardRow(Math.floor(c), n, edge, weights.length);
      rows.push(row);
      if (row.count === 1) weights.push(1.0);
      continue;
    }
    for (let k = 0; k < raw.length; k++) raw[k] /= sum;
    let start = raw.findIndex((w) => Math.abs(w) > ZERO_WEIGHT);
    if (start < 0) start = raw.length;
    const last = raw.findLastIndex((w) => Math.abs(w) > ZERO_WEIGHT);
    const end = last < 0 ? start : last + 1;
    rows.push({ first: first + start, count: end - start, offset: weights.length });
    for (let k = start; k < end; k++) weights.push(raw[k]);
  }
  if (weights.length > MAX_TABLE_WEIGHTS) throw tooLarge(weights.length);
  const rings = s === 1.0 && spec.ratio < 1.0 && weights.some((w) => w < 0.0);
  const ring_taps = rings ? rows.map((r, i) => ringTap(r, left[i])) : [];
  return { n_in: n, edge, rows, weights: Float64Array.from(weights), guarded_rows, outside_rows, ring_taps };
}

/**
 * The table in the layout the texture shaders read (resample_texture.wgsl,
 * "Tables: as in resample.wgsl"), packed as src/gpu/texture.rs packs it:
 * per output a vec4<u32> (first as i32 bits, count, weight offset, 0),
 * rows not re-based and indices left unmapped (the shader maps them by its
 * EDGE override, see edgeCode), and the weights as f32, padded to at
 * least 4 so that no buffer is empty.
 * @param {WeightTable} table
 * @returns {{taps: Uint32Array, weights: Float32Array}}
 */
export function gpuTables(table) {
  const taps = new Uint32Array(table.rows.length * 4);
  table.rows.forEach((r, i) => {
    taps[i * 4] = r.first >>> 0; // (first as i32) as u32: the low 32 bits
    taps[i * 4 + 1] = r.count;
    taps[i * 4 + 2] = r.offset;
  });
  const weights = new Float32Array(Math.max(table.weights.length, 4));
  weights.set(table.weights);
  return { taps, weights };
}

/**
 * A table in the layout of resample_texture.wgsl's `horizontal4`: per
 * block of four outputs, (first input of their common span as i32 bits,
 * span length, index of its first vec4 of weights, a pixel every output
 * reads as i32 bits), and a vec4 of weights per tap (0 outside an output's
 * own taps). Null where `needReference` and some block's outputs share no
 * pixel (a strong box downscale): the per-output kernel runs those.
 * @param {{rows: {first: number, count: number, offset: number}[], weights: Float64Array}} table
 * @param {boolean} needReference
 */
export function gpuBlockTables(table, needReference) {
  const n = table.rows.length;
  const blocks = Math.ceil(n / 4);
  const taps = new Uint32Array(blocks * 4);
  const spans = [];
  let total = 0;
  for (let b = 0; b < blocks; b++) {
    const rows = table.rows.slice(4 * b, 4 * b + 4);
    const live = rows.filter((r) => r.count > 0);
    const lo = live.length ? Math.min(...live.map((r) => r.first)) : rows[0].first;
    const hi = live.length ? Math.max(...live.map((r) => r.first + r.count)) : lo;
    const a = live.length ? Math.max(...live.map((r) => r.first)) : lo;
    const e = live.length ? Math.min(...live.map((r) => r.first + r.count)) : lo;
    if (a >= e && needReference && live.length) return null;
    const ref = a < e ? a + Math.floor((e - a) / 2) : lo;
    taps.set([lo >>> 0, hi - lo, total, ref >>> 0], 4 * b);
    spans.push([rows, lo, hi]);
    total += hi - lo;
  }
  const weights = new Float32Array(Math.max(total, 1) * 4);
  let t = 0;
  for (const [rows, lo, hi] of spans) {
    for (let x = lo; x < hi; x++, t++) {
      rows.forEach((r, k) => {
        if (x >= r.first && x < r.first + r.count) weights[4 * t + k] = table.weights[r.offset + x - r.first];
      });
    }
  }
  return { taps, weights };
}
