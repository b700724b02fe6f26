// SPDX-License-Identifier: MIT OR Apache-2.0
// The options of resize(), checked and defaulted as `nyquist resize` does
// (its README section lists them); every error names the option.

/** The kernel parameters, by the names the CLI and Python give them. */
export const KERNEL_KEYS = ['b', 'c', 'a', 'lobes', 'window', 'beta', 'sigma', 'blur', 'taper', 'clamp'];

const OTHER_KEYS = ['width', 'height', 'scale', 'filter', 'edge', 'light', 'alpha', 'crop', 'shift'];

/** `light`: decode sRGB to linear light first (the default), or filter the stored values. */
const LIGHTS = { linear: 'linear', stored: 'stored', srgb: 'stored' };

/** `alpha`: colour filtered premultiplied by coverage (the default), or every channel alone. */
const ALPHAS = { premultiply: 'premultiply', separate: 'separate', none: 'separate' };

/**
 * The options with their defaults, the output size resolved for a source
 * of `[w, h]` pixels.
 * @param {Record<string, unknown>} options
 * @param {[number, number]} source
 */
export function resolveOptions(options, [w, h]) {
  if (options === null || typeof options !== 'object') {
    throw new Error('options: expected an object such as {width: 800}');
  }
  for (const k of Object.keys(options)) {
    if (options[k] !== undefined && !KERNEL_KEYS.includes(k) && !OTHER_KEYS.includes(k)) {
      throw new Error(`unknown option '${k}' (expected one of ${[...OTHER_KEYS, ...KERNEL_KEYS].join(', ')})`);
    }
  }
  const params = {};
  for (const k of KERNEL_KEYS) {
    if (options[k] !== undefined) params[k] = options[k];
  }
  const crop = options.crop === undefined ? [0, 0, w, h] : numbers(options.crop, 4, 'crop', 'X,Y,W,H');
  if (!(crop[2] > 0 && crop[3] > 0)) {
    throw new Error(`crop: the window must have a positive size, got ${crop[2]}x${crop[3]}`);
  }
  const shift = options.shift === undefined ? [0, 0] : numbers(options.shift, 2, 'shift', 'DX,DY');
  return {
    filter: options.filter ?? 'mitchell',
    params,
    edge: options.edge ?? 'renormalise',
    light: pick(options.light, LIGHTS, 'light', 'linear'),
    alpha: pick(options.alpha, ALPHAS, 'alpha', 'premultiply'),
    crop,
    shift,
    size: outputSize(options, [crop[2], crop[3]], options.crop !== undefined || options.shift !== undefined),
  };
}

/**
 * The output size for a source window of `[cw, ch]` pixels: sides round
 * as max(1, round(n·S)), and one given side keeps the aspect ratio.
 */
export function outputSize({ width, height, scale }, [cw, ch], moved) {
  const round = (v) => Math.max(1, Math.round(v));
  if (scale !== undefined) {
    if (width !== undefined || height !== undefined) {
      throw new Error('scale: give either scale or width/height, not both');
    }
    if (!(typeof scale === 'number' && Number.isFinite(scale) && scale > 0)) {
      throw new Error(`the scale must be a positive finite number, got ${scale}`);
    }
    return [round(cw * scale), round(ch * scale)];
  }
  if (width !== undefined) side(width, 'width');
  if (height !== undefined) side(height, 'height');
  if (width !== undefined && height !== undefined) return [width, height];
  if (width !== undefined) return [width, round((width * ch) / cw)];
  if (height !== undefined) return [round((height * cw) / ch), height];
  if (moved) return [round(cw), round(ch)];
  throw new Error('give the output size: width, height or scale');
}

function side(v, name) {
  if (!(Number.isInteger(v) && v >= 1)) {
    throw new Error(`${name} must be a positive integer, got ${v}`);
  }
}

function numbers(v, n, name, shape) {
  if (!Array.isArray(v) || v.length !== n || !v.every((x) => typeof x === 'number' && Number.isFinite(x))) {
    throw new Error(`${name}: expected ${n} finite numbers [${shape}], got ${JSON.stringify(v)}`);
  }
  return v;
}

function pick(v, names, option, fallback) {
  if (v === undefined) return fallback;
  const got = names[v];
  if (!got) {
    throw new Error(`unknown ${option} '${v}' (expected one of ${Object.keys(names).join(', ')})`);
  }
  return got;
}
