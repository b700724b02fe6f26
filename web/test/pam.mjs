// SPDX-License-Identifier: MIT OR Apache-2.0
// PAM (netpbm P7) files for the tests: the CLI reads and writes them, and
// their pixels are the raw bytes, with no codec between the two sides.
import { readFileSync, writeFileSync } from 'node:fs';

/** Writes `width × height` RGBA8 (or RGB8 with depth 3) pixels. */
export function writePam(path, { width, height, depth, data }) {
  const tuple = depth === 4 ? 'RGB_ALPHA' : 'RGB';
  const head = `P7\nWIDTH ${width}\nHEIGHT ${height}\nDEPTH ${depth}\nMAXVAL 255\nTUPLTYPE ${tuple}\nENDHDR\n`;
  writeFileSync(path, Buffer.concat([Buffer.from(head, 'ascii'), Buffer.from(data)]));
}

/** Reads an 8-bit PAM into `{width, height, depth, data}`. */
export function readPam(path) {
  const buf = readFileSync(path);
  const end = buf.indexOf('ENDHDR\n');
  if (buf.subarray(0, 3).toString() !== 'P7\n' || end < 0) throw new Error(`${path}: not a PAM file`);
  const fields = Object.fromEntries(
    buf.subarray(3, end).toString('ascii').trim().split('\n').map((l) => l.trim().split(/\s+/)),
  );
  const [width, height, depth] = ['WIDTH', 'HEIGHT', 'DEPTH'].map((k) => Number(fields[k]));
  if (Number(fields.MAXVAL) !== 255) throw new Error(`${path}: MAXVAL ${fields.MAXVAL}, expected 255`);
  return { width, height, depth, data: new Uint8Array(buf.subarray(end + 7, end + 7 + width * height * depth)) };
}

/** RGB to RGBA with opaque alpha, for ImageData. */
export function toRgba({ width, height, depth, data }) {
  if (depth === 4) return data;
  const out = new Uint8Array(width * height * 4);
  for (let i = 0; i < width * height; i++) {
    out.set(data.subarray(3 * i, 3 * i + 3), 4 * i);
    out[4 * i + 3] = 255;
  }
  return out;
}

/**
 * A test card chosen to break resamplers: one-pixel lines, a star field,
 * hard edges, a smooth ramp, noise and, with alpha, coverage from 0 to 1
 * (transparent pixels hold bright colour that must lend none).
 */
export function testCard(width, height, depth, seed = 1) {
  let s = seed >>> 0;
  const rand = () => ((s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32);
  const data = new Uint8Array(width * height * depth);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      let rgb;
      if (x % 7 === 3) rgb = [255, 255, 255]; // thin lines
      else if (y < height / 3) rgb = [(x * 255) / (width - 1), (y * 3 * 255) / height, 128]; // ramps
      else if (y < (2 * height) / 3) rgb = rand() < 0.05 ? [255, 250, 240] : [5, 5, 12]; // stars
      else rgb = [rand() * 255, rand() * 255, rand() * 255]; // noise
      const i = (y * width + x) * depth;
      data.set(rgb.map(Math.round), i);
      if (depth === 4) {
        data[i + 3] = x < width / 4 ? 0 : Math.min(255, Math.round(((x + y) * 255) / (width + height - 2)) + (x % 5 === 0 ? 0 : 40));
      }
    }
  }
  return { width, height, depth, data };
}
