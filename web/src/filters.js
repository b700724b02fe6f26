// SPDX-License-Identifier: MIT OR Apache-2.0
// filters.js: nyquist's separable filter kernels, their shaping (blur,
// taper, clamp), the names and presets that pick them, and the words of
// their errors, ported from src/special.rs, src/filter/{mod,table}.rs,
// src/names.rs and src/kernel.rs. Same formulas, same order of operations
// and same constants as the Rust, so that every weight comes out as the
// Rust one up to the last bit of the libm calls (sin, cos, exp).
//
// Polar (EWA) kernels are not in the web package: `ewa-*` presets and the
// `polar` parameter are refused.

const PI = Math.PI;

// ---------------------------------------------------------------------------
// Numbers and words as Rust writes them.

/** Rust's `f64::round`: half away from zero (Math.round rounds half up). */
function roundHalfAway(v) {
  return Math.sign(v) * Math.round(Math.abs(v));
}

/**
 * An f64 as Rust's `Display` writes it: shortest round-trip digits, never
 * an exponent, `NaN`, `inf`, `-inf`, `-0`.
 * @param {number} v
 * @returns {string}
 */
export function rustF64(v) {
  if (Number.isNaN(v)) return 'NaN';
  if (v === Infinity) return 'inf';
  if (v === -Infinity) return '-inf';
  if (v === 0) return Object.is(v, -0) ? '-0' : '0';
  let s = String(Math.abs(v));
  const m = /^(\d)(?:\.(\d+))?e([+-]\d+)$/.exec(s);
  if (m) {
    const digits = m[1] + (m[2] ?? '');
    const e = Number(m[3]);
    s = e >= 0 ? digits + '0'.repeat(e - (digits.length - 1)) : '0.' + '0'.repeat(-e - 1) + digits;
  }
  return (v < 0 ? '-' : '') + s;
}

/** Rust's `{v:.4}`: JS's toFixed, but a tie (an odd multiple of 1/32) goes to even. */
function fixed4(v) {
  if (!Number.isInteger(v * 32) || (v * 32) % 2 === 0) return v.toFixed(4);
  const k = Math.floor(Math.abs(v) * 1e4); // |v|·10⁴ = k + ½ exactly
  const digits = String(k % 2 === 0 ? k : k + 1).padStart(5, '0');
  return `${v < 0 ? '-' : ''}${digits.slice(0, -4)}.${digits.slice(-4)}`;
}

/** A parameter value in a few characters (Rust's `filter::short`). */
function short(v) {
  if (v === 0 || (Math.abs(v) >= 1e-3 && Math.abs(v) < 1e6)) {
    return fixed4(v).replace(/0+$/, '').replace(/\.$/, '');
  }
  return v.toExponential(3).replace('e+', 'e');
}

/** ASCII-only lower case, as Rust's `to_ascii_lowercase`. */
function asciiLower(s) {
  return s.replace(/[A-Z]/g, (c) => c.toLowerCase());
}

// ---------------------------------------------------------------------------
// Special functions (src/special.rs).

/** Reduces x to r ∈ [−1, 1] with x ≡ r (mod 2); exact in f64. */
function reduceMod2(x) {
  return x - 2.0 * roundHalfAway(x * 0.5);
}

/** sin(πx), exact zero at every integer (argument folded into [−½, ½]). */
export function sinPi(x) {
  const r = reduceMod2(x);
  const folded = r > 0.5 ? 1.0 - r : r < -0.5 ? -1.0 - r : r;
  return Math.sin(PI * folded);
}

/** cos(πx), with the same reduction as sinPi. */
export function cosPi(x) {
  const r = Math.abs(reduceMod2(x));
  return r > 0.5 ? -Math.cos(PI * (1.0 - r)) : Math.cos(PI * r);
}

/** sin(πx)/(πx), 1 at 0 (a Taylor series near 0). */
export function sinc(x) {
  if (Math.abs(x) < 1e-4) {
    const p2 = (PI * x) * (PI * x);
    return 1.0 - p2 / 6.0 + (p2 * p2) / 120.0;
  }
  return sinPi(x) / (PI * x);
}

/** I₀(x)·e^(−|x|): power series below 15, asymptotic expansion above. */
export function besselI0Scaled(x) {
  const ax = Math.abs(x);
  let term = 1.0;
  let sum = 1.0;
  if (ax < 15.0) {
    const q = (ax * ax) / 4.0;
    let k = 1.0;
    while (term > 1e-17 * sum) {
      term *= q / (k * k);
      sum += term;
      k += 1.0;
    }
    return sum * Math.exp(-ax);
  }
  for (let k = 1; k < 30; k++) {
    const next = (term * (2.0 * k - 1.0) * (2.0 * k - 1.0)) / (k * 8.0 * ax);
    if (Math.abs(next) > Math.abs(term)) break;
    term = next;
    sum += term;
    if (Math.abs(term) < 1e-17 * sum) break;
  }
  return sum / Math.sqrt(2.0 * PI * ax);
}

const BESSEL_SERIES_BELOW = 12.0;

/** J₀ or J₁ (order 0 or 1): power series below 12, Hankel's expansion above. */
function besselJ(order, x) {
  const [ax, sign] = x < 0.0 && order === 1 ? [-x, -1.0] : [Math.abs(x), 1.0];
  const n = order;
  if (ax < BESSEL_SERIES_BELOW) {
    const h = ax / 2.0;
    let term = order === 1 ? h : 1.0;
    let sum = term;
    let k = 1.0;
    while (Math.abs(term) > 1e-18 * Math.max(Math.abs(sum), 1e-300) || k < 3.0) {
      term *= -(h * h) / (k * (k + n));
      sum += term;
      k += 1.0;
      if (k > 200.0) break;
    }
    return sign * sum;
  }
  const mu = 4.0 * n * n;
  let p = 1.0;
  let q = 0.0;
  let term = 1.0;
  for (let k = 1; k < 60; k++) {
    const odd = 2.0 * k - 1.0;
    const next = (term * (mu - odd * odd)) / (k * 8.0 * ax);
    if (Math.abs(next) >= Math.abs(term)) break;
    term = next;
    if (k % 4 === 1) q += term;
    else if (k % 4 === 2) p -= term;
    else if (k % 4 === 3) q -= term;
    else p += term;
    if (Math.abs(term) < 1e-17) break;
  }
  const chi = ax - ((2.0 * n + 1.0) * PI) / 4.0;
  return sign * Math.sqrt(2.0 / (PI * ax)) * (p * Math.cos(chi) - q * Math.sin(chi));
}

/** J₀(x), the Bessel function of the first kind of order 0. */
export function besselJ0(x) {
  return besselJ(0, x);
}

/** J₁(x), the Bessel function of the first kind of order 1. */
export function besselJ1(x) {
  return besselJ(1, x);
}

/** 2·J₁(πx)/(πx), 1 at 0: the jinc. */
export function jinc(x) {
  const ax = Math.abs(x);
  if (ax < 1e-4) {
    const p2 = (PI * x) * (PI * x);
    return 1.0 - p2 / 8.0 + (p2 * p2) / 192.0;
  }
  return (2.0 * besselJ1(PI * ax)) / (PI * ax);
}

/** McMahon's estimate of J₁'s n-th zero, refined by Newton's method, over π. */
function findJincZero(n) {
  const beta = (n + 0.25) * PI;
  let x = beta - 3.0 / (8.0 * beta) + 3.0 / (128.0 * (beta * (beta * beta)));
  for (let i = 0; i < 20; i++) {
    const f = besselJ1(x);
    const step = f / (besselJ0(x) - f / x);
    x -= step;
    if (Math.abs(step) < 1e-15 * x) break;
  }
  return x / PI;
}

const jincZeros = new Map();

/** The n-th positive zero of jinc (n ≥ 1): 1.2197, 2.2331, 3.2383, …, cached. */
export function jincZero(n) {
  let z = jincZeros.get(n);
  if (z === undefined) {
    z = findJincZero(n);
    jincZeros.set(n, z);
  }
  return z;
}

// ---------------------------------------------------------------------------
// Names (src/names.rs, src/filter/table.rs).

/** Optimal string alignment distance (Levenshtein plus neighbour swaps). */
function distance(a, b) {
  const [x, y] = [Array.from(a), Array.from(b)];
  const rows = Array.from({ length: x.length + 1 }, (_, i) => {
    const row = new Array(y.length + 1).fill(0);
    row[0] = i;
    return row;
  });
  for (let j = 0; j <= y.length; j++) rows[0][j] = j;
  for (let i = 1; i <= x.length; i++) {
    for (let j = 1; j <= y.length; j++) {
      const cost = x[i - 1] !== y[j - 1] ? 1 : 0;
      let d = Math.min(rows[i - 1][j] + 1, rows[i][j - 1] + 1, rows[i - 1][j - 1] + cost);
      if (i > 1 && j > 1 && x[i - 1] === y[j - 2] && x[i - 2] === y[j - 1]) {
        d = Math.min(d, rows[i - 2][j - 2] + 1);
      }
      rows[i][j] = d;
    }
  }
  return rows[x.length][y.length];
}

/**
 * The candidate nearest to a mistyped `name` (case-insensitive), if at most
 * a third of the longer name's letters differ and one letter is right.
 * @param {string} name
 * @param {Iterable<string>} candidates
 * @returns {string | undefined}
 */
export function nearest(name, candidates) {
  const lname = asciiLower(name);
  const len = Array.from(lname).length;
  let best;
  let bestD = Infinity;
  for (const c of candidates) {
    const d = distance(lname, asciiLower(c));
    const clen = Array.from(c).length;
    if (d * 3 <= Math.max(len, clen) && d < clen && d < bestD) [best, bestD] = [c, d];
  }
  return best;
}

/** Every name the filter table lists (FILTERS), with its parameters in keyword spelling. */
const FILTERS = [
  ['cubic', 'b=B (default 1/3) c=C (default 1/3)', 'Mitchell–Netravali (B, C) cubic'],
  ['bspline', '', 'cubic B=1, C=0: positive, smooth, blurry'],
  ['hermite', '', 'cubic B=0, C=0'],
  ['catmull-rom', '', 'cubic B=0, C=1/2: interpolating (Pillow BICUBIC, Keys a=-0.5)'],
  ['mitchell', '', 'cubic B=1/3, C=1/3: the recommended compromise'],
  ['robidoux', '', 'cubic B=12/(19+9√2), C=113/(58+216√2)'],
  ['robidoux-sharp', '', 'cubic B=6/(13+7√2), C=7/(2+12√2)'],
  ['keys', 'a=A (default -0.5)', 'cubic B=0, C=-a (OpenCV: a=-0.75)'],
  ['sinc', 'lobes=N (default 3)', 'truncated sinc: sharp, rings'],
  ['windowed', 'window=W lobes=N (default 3) beta=β (kaiser)',
    'windowed sinc; W is lanczos, hann, hamming, blackman, kaiser, welch, jinc'],
  ['lanczos', 'lobes=N (default 3)', 'sinc(x)·sinc(x/N)'],
  ['lanczos2, lanczos3, lanczos4', '', 'lanczos with 2, 3 or 4 lobes'],
  ['hann, hamming, blackman, welch', 'lobes=N (default 3)', 'sinc with that window'],
  ['kaiser', 'beta=β (default 6.5) lobes=N (default 3)', 'Kaiser-windowed sinc'],
  ['box', '', '1 on [-1/2, 1/2): area average when shrinking'],
  ['nearest', '', "point sampling: every output value is an input's"],
  ['triangle', '', '1-|x|: bilinear'],
  ['gaussian', 'sigma=σ (default 0.5)', 'exp(-x²/2σ²), cut at 4σ'],
  ['jinc', 'lobes=N (default 3) window=W (default none)',
    "2·J1(πx)/(πx) cut at its N-th zero, optionally windowed: the polar filters' kernel"],
  ['ginseng', 'lobes=N (default 3)', 'sinc windowed by jinc (libplacebo)'],
  ['mks2013', '', 'Magic Kernel Sharp 2013: piecewise quadratic, support 2.5 (pica)'],
  ['mks2021', '', 'Magic Kernel Sharp 2021: piecewise quadratic, support 4.5'],
];

/** Other filter names, as (alias, canonical name). */
const ALIASES = [
  ['b-spline', 'bspline'], ['catmullrom', 'catmull-rom'], ['catrom', 'catmull-rom'],
  ['robidouxsharp', 'robidoux-sharp'], ['windowed-sinc', 'windowed'], ['point', 'nearest'],
  ['linear', 'triangle'], ['bilinear', 'triangle'], ['tent', 'triangle'], ['hanning', 'hann'],
  ['magic-kernel-sharp-2013', 'mks2013'], ['magic-kernel-sharp-2021', 'mks2021'],
];

/** The windows a windowed sinc accepts, and their aliases. */
export const WINDOWS = ['lanczos', 'hann', 'hamming', 'blackman', 'kaiser', 'welch', 'jinc'];
const WINDOW_ALIASES = [['hanning', 'hann'], ['sinc', 'lanczos']];

/** The presets, in `nyquist filters` order; `polar` ones are refused here. */
const PRESETS = [
  ['ewa-lanczos', 'polar jinc windowed by jinc, radius 3.2383 (libplacebo ewa_lanczos)'],
  ['ewa-lanczossharp', 'ewa-lanczos with blur 0.98125 (libplacebo; ImageMagick -filter LanczosSharp -distort Resize)'],
  ['ewa-lanczos4sharpest', 'polar jinc-jinc, 4 lobes, blur 0.88451 (libplacebo)'],
  ['ewa-robidoux', "polar robidoux cubic (ImageMagick's -distort Resize default)"],
  ['ewa-robidouxsharp', 'polar robidoux-sharp cubic (libplacebo, ImageMagick)'],
  ['ewa-hann', 'polar jinc windowed by hann, radius 3.2383 (libplacebo)'],
  ['ewa-ginseng', 'polar jinc windowed by sinc, radius 3.2383 (libplacebo)'],
  ['ewa-jinc', 'polar unwindowed jinc, radius 3.2383 (libplacebo): sharpest, rings most'],
  ['lanczossharp', 'lanczos3 with blur 0.98125 (ImageMagick LanczosSharp)'],
  ['lanczos2sharp', 'lanczos2 with blur 0.95500 (ImageMagick Lanczos2Sharp)'],
  ['mitchell-clamp', 'mitchell with its negative lobes clamped off (libplacebo)'],
];

/** Every accepted filter name: the table's, split, then the aliases. */
function filterNames() {
  return FILTERS.flatMap(([n]) => n.split(', ')).concat(ALIASES.map(([a]) => a));
}

/**
 * The filters and separable presets, as Python's `nyquist.filters()` lists
 * them: so that a page can offer the names the planner takes.
 * @returns {{name: string, aliases: string[], params: string, about: string}[]}
 */
export function filters() {
  const list = FILTERS.flatMap(([names, params, about]) =>
    names.split(', ').map((name) => ({
      name,
      aliases: ALIASES.filter(([, n]) => n === name).map(([a]) => a),
      params,
      about,
    })));
  for (const [name, about] of PRESETS) {
    if (name.startsWith('ewa-')) continue;
    list.push({ name, aliases: [], params: "blur= taper= clamp= override the preset's", about });
  }
  return list;
}

// ---------------------------------------------------------------------------
// Errors (FilterError's Display, keyword spelling).

const LIST_HINT = 'filters() lists them';

/** An Error carrying the Rust FilterError's words. */
const filterError = (message) => new Error(message);

const suggest = (n) => (n === undefined ? '' : `; did you mean '${n}'?`);
const unknownFilter = (name, near) =>
  Object.assign(filterError(`unknown filter '${name}'${suggest(near)} (${LIST_HINT})`), { unknownFilter: name });
const unknownWindow = (name, near) =>
  filterError(`unknown window '${name}'${suggest(near)} (expected one of ${WINDOWS.join(', ')})`);
const notFinite = (param, v) => filterError(`filter parameter ${param} must be finite, got ${rustF64(v)}`);
const unused = (param, filter) => filterError(`${param} does not apply to filter='${filter}'`);
const outOfRange = (param, v, expected) =>
  filterError(`filter parameter ${param} = ${rustF64(v)} is out of range: expected ${expected}`);

/** The message for the polar kernels the web package leaves out. */
export const POLAR_REFUSED = 'polar filters (ewa-…) are not in the web package; use the separable kernels';

// ---------------------------------------------------------------------------
// Windows and filters (src/filter/mod.rs). A window is {kind, beta?}; a
// filter is {kind, ...its parameters}.

const DEFAULT_KAISER_BETA = 6.5;
const MAX_LOBES = 64;

/** Parses a window name (`beta` is kaiser's only). */
function parseWindow(name, beta) {
  switch (asciiLower(name)) {
    case 'lanczos': case 'sinc': return { kind: 'lanczos' };
    case 'hann': case 'hanning': return { kind: 'hann' };
    case 'hamming': return { kind: 'hamming' };
    case 'blackman': return { kind: 'blackman' };
    case 'kaiser': return { kind: 'kaiser', beta: beta ?? DEFAULT_KAISER_BETA };
    case 'welch': return { kind: 'welch' };
    case 'jinc': return { kind: 'jinc' };
    default:
      throw unknownWindow(name, nearest(name, WINDOWS.concat(WINDOW_ALIASES.map(([a]) => a))));
  }
}

/** A window at t ∈ [−1, 1]. */
function windowEval(w, t) {
  switch (w.kind) {
    case 'lanczos': return sinc(t);
    case 'hann': return 0.5 + 0.5 * cosPi(t);
    case 'hamming': return 0.54 + 0.46 * cosPi(t);
    case 'blackman': return 0.42 + 0.5 * cosPi(t) + 0.08 * cosPi(2.0 * t);
    case 'kaiser': {
      const s = Math.sqrt(Math.max(1.0 - t * t, 0.0));
      return (besselI0Scaled(w.beta * s) / besselI0Scaled(w.beta)) * Math.exp(w.beta * (s - 1.0));
    }
    case 'welch': return 1.0 - t * t;
    default: return jinc(t * jincZero(1));
  }
}

/** The Mitchell–Netravali cubic, in Horner form. */
function cubic(b, c, x) {
  x = Math.abs(x);
  if (x < 1.0) {
    return (((12.0 - 9.0 * b - 6.0 * c) * x + (-18.0 + 12.0 * b + 6.0 * c)) * x * x + (6.0 - 2.0 * b)) / 6.0;
  }
  if (x < 2.0) {
    return ((((-b - 6.0 * c) * x + (6.0 * b + 30.0 * c)) * x + (-12.0 * b - 48.0 * c)) * x + (8.0 * b + 24.0 * c)) / 6.0;
  }
  return 0.0;
}

/** Magic Kernel Sharp 2013 (pica's mks2013). */
function mks2013(x) {
  x = Math.abs(x);
  if (x <= 0.5) return 17.0 / 16.0 - (7.0 / 4.0) * x * x;
  if (x <= 1.5) return (1.0 - x) * (7.0 / 4.0 - x);
  if (x < 2.5) return (-(x - 2.5) * (x - 2.5)) / 8.0;
  return 0.0;
}

/** Magic Kernel Sharp 2021. */
function mks2021(x) {
  x = Math.abs(x);
  if (x <= 0.5) return 577.0 / 576.0 - (239.0 / 144.0) * x * x;
  if (x <= 1.5) return (140.0 * x * x - 379.0 * x + 239.0) / 144.0;
  if (x <= 2.5) return -(24.0 * x * x - 113.0 * x + 130.0) / 144.0;
  if (x <= 3.5) return (4.0 * x * x - 27.0 * x + 45.0) / 144.0;
  if (x < 4.5) return (-(2.0 * x - 9.0) * (2.0 * x - 9.0)) / 1152.0;
  return 0.0;
}

const S2 = Math.sqrt(2);
const ROBIDOUX = { kind: 'cubic', b: 12.0 / (19.0 + 9.0 * S2), c: 113.0 / (58.0 + 216.0 * S2) };
const ROBIDOUX_SHARP = { kind: 'cubic', b: 6.0 / (13.0 + 7.0 * S2), c: 7.0 / (2.0 + 12.0 * S2) };
const MITCHELL = { kind: 'cubic', b: 1.0 / 3.0, c: 1.0 / 3.0 };

/** Support radius R of a filter: k(x) = 0 for |x| ≥ R. */
function filterSupport(f) {
  switch (f.kind) {
    case 'cubic': return 2.0;
    case 'sinc': case 'windowed': return f.lobes;
    case 'box': case 'nearest': return 0.5;
    case 'triangle': return 1.0;
    case 'gaussian': return 4.0 * f.sigma;
    case 'jinc': return jincZero(f.lobes);
    case 'mks2013': return 2.5;
    default: return 4.5;
  }
}

/** A filter at x. */
function filterEval(f, x) {
  switch (f.kind) {
    case 'cubic': return cubic(f.b, f.c, x);
    case 'sinc': return Math.abs(x) < f.lobes ? sinc(x) : 0.0;
    case 'windowed': return Math.abs(x) < f.lobes ? sinc(x) * windowEval(f.window, x / f.lobes) : 0.0;
    case 'box': case 'nearest': return x >= -0.5 && x < 0.5 ? 1.0 : 0.0;
    case 'triangle': return Math.max(1.0 - Math.abs(x), 0.0);
    case 'gaussian':
      return Math.abs(x) < 4.0 * f.sigma ? Math.exp((-x * x) / (2.0 * f.sigma * f.sigma)) : 0.0;
    case 'jinc': {
      const r = jincZero(f.lobes);
      if (!(Math.abs(x) < r)) return 0.0;
      return jinc(x) * (f.window ? windowEval(f.window, x / r) : 1.0);
    }
    case 'mks2013': return mks2013(x);
    default: return mks2021(x);
  }
}

/** The filter without its window (sinc or jinc), 0 outside the support. */
function filterUnwindowed(f, x) {
  const inside = Math.abs(x) < filterSupport(f);
  if (f.kind === 'windowed') return inside ? sinc(x) : 0.0;
  if (f.kind === 'jinc') return inside ? jinc(x) : 0.0;
  return filterEval(f, x);
}

/** A filter's short canonical name (Rust's `Filter::label`). */
function filterLabel(f) {
  const w = f.window;
  switch (f.kind) {
    case 'cubic': return `cubic(B=${short(f.b)},C=${short(f.c)})`;
    case 'sinc': return `sinc${f.lobes}`;
    case 'windowed':
      if (w.kind === 'lanczos') return `lanczos${f.lobes}`;
      if (w.kind === 'kaiser') return `kaiser${f.lobes}(β=${short(w.beta)})`;
      if (w.kind === 'jinc') return `ginseng${f.lobes}`;
      return `${w.kind}${f.lobes}`;
    case 'gaussian': return `gaussian(σ=${short(f.sigma)})`;
    case 'jinc':
      if (!w) return `jinc${f.lobes}`;
      return `jinc-${w.kind === 'lanczos' ? 'sinc' : w.kind}${f.lobes}`;
    default: return f.kind;
  }
}

/** A finite value, or Rust's NotFinite error. */
function finite(param, v) {
  if (!Number.isFinite(v)) throw notFinite(param, v);
  return v;
}

/** The filter `lname` (lower case) names, its parameters checked (Filter::from_name). */
function fromName(name, p) {
  const lname = asciiLower(name);
  const lobes = (dflt) => {
    const n = p.lobes ?? dflt;
    if (!(n >= 1 && n <= MAX_LOBES)) throw outOfRange('lobes', n, 'an integer from 1 to 64');
    return n;
  };
  const beta = p.beta === undefined ? undefined : finite('beta', p.beta);
  if (beta !== undefined && !(beta >= 0.0 && beta <= 700.0)) throw outOfRange('beta', beta, '0 ≤ β ≤ 700');
  const windowed = (window, dflt) => ({ kind: 'windowed', window, lobes: lobes(dflt) });
  switch (lname) {
    case 'cubic':
      return { kind: 'cubic', b: finite('b', p.b ?? 1.0 / 3.0), c: finite('c', p.c ?? 1.0 / 3.0) };
    case 'bspline': case 'b-spline': return { kind: 'cubic', b: 1.0, c: 0.0 };
    case 'hermite': return { kind: 'cubic', b: 0.0, c: 0.0 };
    case 'catmull-rom': case 'catmullrom': case 'catrom': return { kind: 'cubic', b: 0.0, c: 0.5 };
    case 'mitchell': return { ...MITCHELL };
    case 'robidoux': return { ...ROBIDOUX };
    case 'robidoux-sharp': case 'robidouxsharp': return { ...ROBIDOUX_SHARP };
    case 'keys': return { kind: 'cubic', b: 0.0, c: -finite('a', p.a ?? -0.5) };
    case 'sinc': return { kind: 'sinc', lobes: lobes(3) };
    case 'windowed': case 'windowed-sinc': return windowed(parseWindow(p.window ?? 'lanczos', beta), 3);
    case 'lanczos': return windowed({ kind: 'lanczos' }, 3);
    case 'lanczos2': case 'lanczos3': case 'lanczos4': {
      const n = Number(lname[7]);
      if (p.lobes !== undefined && p.lobes !== n) {
        throw outOfRange('lobes', p.lobes,
          'nothing, or the lobe count in the name (lanczos takes any lobe count)');
      }
      return { kind: 'windowed', window: { kind: 'lanczos' }, lobes: n };
    }
    case 'hann': case 'hanning': case 'hamming': case 'blackman': case 'welch': case 'kaiser':
      return windowed(parseWindow(lname, beta), 3);
    case 'box': return { kind: 'box' };
    case 'nearest': case 'point': return { kind: 'nearest' };
    case 'triangle': case 'linear': case 'bilinear': case 'tent': return { kind: 'triangle' };
    case 'gaussian': {
      const sigma = finite('sigma', p.sigma ?? 0.5);
      if (!(sigma >= 0.05 && sigma <= 1000.0)) throw outOfRange('sigma', sigma, '0.05 ≤ σ ≤ 1000');
      return { kind: 'gaussian', sigma };
    }
    case 'jinc': {
      const window = p.window === undefined ? undefined : parseWindow(p.window, beta);
      return { kind: 'jinc', window, lobes: lobes(3) };
    }
    case 'ginseng': return windowed({ kind: 'jinc' }, 3);
    case 'mks2013': case 'magic-kernel-sharp-2013': return { kind: 'mks2013' };
    case 'mks2021': case 'magic-kernel-sharp-2021': return { kind: 'mks2021' };
    default:
      throw unknownFilter(name, nearest(name, filterNames()));
  }
}

/**
 * The filter `name` (or what the parameters imply) names, and that name,
 * refusing the parameters it does not take (Filter::resolve).
 */
function resolveFilter(name, p, dflt) {
  if (name === undefined) {
    if (p.b !== undefined || p.c !== undefined) name = 'cubic';
    else if (p.a !== undefined) name = 'keys';
    else if (p.window !== undefined) name = 'windowed';
    else name = dflt;
  }
  const f = fromName(name, p);
  const check = (param, used) => {
    if (p[param] !== undefined && !used) throw unused(param, name);
  };
  const lname = asciiLower(name);
  const isCubicBC = lname === 'cubic' || lname === 'bicubic';
  check('b', isCubicBC);
  check('c', isCubicBC);
  check('a', lname === 'keys');
  check('lobes', ['sinc', 'windowed', 'jinc'].includes(f.kind));
  check('window', ['windowed', 'windowed-sinc', 'jinc'].includes(lname));
  check('beta', (f.kind === 'windowed' || f.kind === 'jinc') && f.window?.kind === 'kaiser');
  check('sigma', f.kind === 'gaussian');
  return { filter: f, name };
}

// ---------------------------------------------------------------------------
// Kernels: a filter shaped by blur, taper and clamp (src/kernel.rs).

const LANCZOS_SHARP_BLUR = 0.9812505644269356;
const LANCZOS2_SHARP_BLUR = 0.9549963639785485;
const NO_SHAPE = { blur: 1.0, taper: 0.0, clamp: 0.0 };

/** The separable preset `name` (canonical) names, as {filter, shape}, if it is one. */
function preset(name) {
  switch (name) {
    case 'lanczossharp':
      return { filter: { kind: 'windowed', window: { kind: 'lanczos' }, lobes: 3 },
        shape: { ...NO_SHAPE, blur: LANCZOS_SHARP_BLUR } };
    case 'lanczos2sharp':
      return { filter: { kind: 'windowed', window: { kind: 'lanczos' }, lobes: 2 },
        shape: { ...NO_SHAPE, blur: LANCZOS2_SHARP_BLUR } };
    case 'mitchell-clamp': return { filter: { ...MITCHELL }, shape: { ...NO_SHAPE, clamp: 1.0 } };
    default: return undefined;
  }
}

/** A filter name as presets are looked up: lower case, `_` as `-`. */
function canonical(name) {
  return asciiLower(name).replaceAll('_', '-');
}

/** The shaped kernel at x (Kernel::eval, libplacebo's pl_filter_sample). */
function shapedEval(filter, shape, support, x) {
  const { blur, taper, clamp } = shape;
  if (blur === 1.0 && taper === 0.0 && clamp === 0.0) return filterEval(filter, x);
  const r = support;
  const ax = Math.abs(x);
  if (ax >= r) return 0.0;
  const tapered = ax <= taper ? 0.0 : (ax - taper) / (1.0 - taper / r);
  const w = filter.window;
  const k = w ? filterUnwindowed(filter, tapered / blur) * windowEval(w, ax / r)
    : filterEval(filter, tapered / blur);
  return k < 0.0 ? (1.0 - clamp) * k : k;
}

/** The kernel's label: the filter's, then its shaping in brackets. */
function kernelLabel(filter, shape) {
  const parts = [];
  if (shape.blur !== 1.0) parts.push(`blur=${short(shape.blur)}`);
  if (shape.taper !== 0.0) parts.push(`taper=${short(shape.taper)}`);
  if (shape.clamp !== 0.0) parts.push(`clamp=${short(shape.clamp)}`);
  const s = filterLabel(filter);
  return parts.length ? `${s}[${parts.join(',')}]` : s;
}

/** The parameter keywords and the types they take, in Python's words. */
const PARAM_TYPES = {
  b: 'a number', c: 'a number', a: 'a number', lobes: 'an integer', window: 'a window name',
  beta: 'a number', sigma: 'a number', blur: 'a number', taper: 'a number', clamp: 'a number',
  polar: 'True or False',
};

/** The parameters with null/undefined dropped and every type checked. */
function checkedParams(params) {
  const p = {};
  for (const [key, v] of Object.entries(params ?? {})) {
    const what = PARAM_TYPES[key];
    if (what === undefined) {
      throw new Error(`unexpected filter parameter '${key}'${suggest(nearest(key, Object.keys(PARAM_TYPES)))}`);
    }
    if (v === undefined || v === null) continue;
    const ok = key === 'window' ? typeof v === 'string'
      : key === 'polar' ? typeof v === 'boolean'
        : key === 'lobes' ? Number.isInteger(v) : typeof v === 'number';
    if (!ok) throw new Error(`${key} must be ${what}, got ${typeof v === 'string' ? `'${v}'` : String(v)}`);
    p[key] = v;
  }
  return p;
}

/** A shaping value checked as Kernel::resolve checks it. */
function shapeValue(param, v, ok, expected) {
  if (!Number.isFinite(v)) throw notFinite(param, v);
  if (!ok) throw outOfRange(param, v, expected);
  return v;
}

/**
 * @typedef {object} Kernel
 * @property {string} name     the name resolved (canonical spelling)
 * @property {(x: number) => number} eval   the shaped kernel at x
 * @property {number} support  radius R·blur: eval is 0 for |x| ≥ support
 * @property {boolean} widens  whether the kernel widens with the downscale ratio
 * @property {string} label    a short canonical name, as Rust's Kernel::label
 * @property {object} filter   the 1-D filter ({kind, ...parameters})
 * @property {{blur: number, taper: number, clamp: number}} shape
 */

/**
 * The kernel that `name` (a filter, alias or separable preset; none means
 * what the parameters imply, else "mitchell") and `params` describe, by
 * Rust's Kernel::resolve rule: so that a page builds the tables the CLI
 * and Python would. Throws an Error in the Rust (keyword) words.
 * @param {string | null | undefined} name
 * @param {{b?: number, c?: number, a?: number, lobes?: number, window?: string, beta?: number,
 *   sigma?: number, blur?: number, taper?: number, clamp?: number, polar?: boolean}} [params]
 * @returns {Kernel}
 */
export function resolveKernel(name, params = {}) {
  const p = checkedParams(params);
  if (name !== undefined && name !== null && typeof name !== 'string') {
    throw new Error(`filter must be a filter name (${LIST_HINT}), got ${String(name)}`);
  }
  const given = name ?? undefined;
  const cname = given === undefined ? undefined : canonical(given);
  const polarPreset = cname?.startsWith('ewa-') && PRESETS.some(([n]) => n === cname);
  if (p.polar || polarPreset) throw new Error(POLAR_REFUSED);
  let k = cname === undefined ? undefined : preset(cname);
  let resolved = cname;
  if (k) {
    const fixed = ['b', 'c', 'a', 'lobes', 'window', 'beta', 'sigma'].find((q) => p[q] !== undefined);
    if (fixed) throw unused(fixed, given);
  } else {
    try {
      const f = resolveFilter(cname, p, 'mitchell');
      k = { filter: f.filter, shape: { ...NO_SHAPE } };
      resolved = f.name;
    } catch (e) {
      // The nearest name among the presets too.
      const n = e.unknownFilter;
      throw n === undefined ? e : unknownFilter(n, nearest(n, filterNames().concat(PRESETS.map(([q]) => q))));
    }
  }
  const filterName = given ?? 'mitchell';
  if (k.filter.kind === 'nearest') {
    const shaping = ['blur', 'taper', 'clamp'].find((q) => p[q] !== undefined);
    if (shaping) throw unused(shaping, filterName);
  }
  const shape = k.shape;
  if (p.blur !== undefined) shape.blur = shapeValue('blur', p.blur, p.blur >= 0.01 && p.blur <= 100.0, '0.01 ≤ blur ≤ 100');
  if (p.clamp !== undefined) shape.clamp = shapeValue('clamp', p.clamp, p.clamp >= 0.0 && p.clamp <= 1.0, '0 ≤ clamp ≤ 1');
  if (p.taper !== undefined) {
    const ok = p.taper >= 0.0 && p.taper < filterSupport(k.filter) * shape.blur;
    shape.taper = shapeValue('taper', p.taper, ok, "0 ≤ taper < the kernel's radius");
  }
  return makeKernel(resolved, k.filter, shape);
}

/** A frozen kernel object over a filter and its shape. */
function makeKernel(name, filter, shape) {
  const support = filterSupport(filter) * shape.blur;
  return Object.freeze({
    name,
    filter: Object.freeze(filter),
    shape: Object.freeze(shape),
    support,
    widens: filter.kind !== 'nearest',
    label: kernelLabel(filter, shape),
    eval: (x) => shapedEval(filter, shape, support, x),
  });
}
