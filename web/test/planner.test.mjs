// SPDX-License-Identifier: MIT OR Apache-2.0
// The web planner against the Rust tables (golden/tables.json, written by
// tests/library/web_golden.rs): same supports, same tap rows, the same f64
// weights up to the libm calls, and the same words for bad options.
// Run: node --test web/test/

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';

import {
  gpuBlockTables,
  resolveKernel, weightTable, gpuTables, filters, EDGES, parseEdge, edgeCode, mapEdge, POLAR_REFUSED,
} from '../src/planner.js';

const golden = JSON.parse(readFileSync(new URL('./golden/tables.json', import.meta.url), 'utf8'));
const label = (t) => `${t.name} ${JSON.stringify(t.params)} ${t.n_in}→${t.n_out} `
  + `crop ${t.crop_start}+${t.crop_len} shift ${t.shift} ${t.edge}`;
const tableOf = (t) => weightTable(resolveKernel(t.name, t.params),
  { n_in: t.n_in, n_out: t.n_out, crop_start: t.crop_start, crop_len: t.crop_len, shift: t.shift }, t.edge);

test('the golden file holds tables and errors', () => {
  assert.ok(golden.tables.length > 0 && golden.errors.length > 0);
});

test('every kernel has the Rust support radius', () => {
  for (const t of golden.tables) {
    const support = resolveKernel(t.name, t.params).support;
    assert.ok(Math.abs(support - t.support) <= 1e-12, `${label(t)}: support ${support}, Rust ${t.support}`);
  }
});

test('every table has the Rust tap rows exactly', () => {
  for (const t of golden.tables) {
    const rows = tableOf(t).rows.map((r) => [r.first, r.count, r.offset]);
    assert.deepEqual(rows, t.rows, label(t));
  }
});

test('every weight is within 1e-13 of the Rust one', (ctx) => {
  let worst = 0;
  let checked = 0;
  let exact = 0;
  for (const t of golden.tables) {
    const w = tableOf(t).weights;
    assert.equal(w.length, t.weights.length, label(t));
    t.weights.forEach((g, k) => {
      const d = Math.abs(w[k] - g);
      worst = Math.max(worst, d);
      exact += d === 0 ? 1 : 0;
      assert.ok(d <= 1e-13, `${label(t)}: weight ${k} is ${w[k]}, Rust ${g}`);
    });
    checked += w.length;
  }
  ctx.diagnostic(`${golden.tables.length} tables, ${checked} weights (${exact} bit-exact), worst |diff| ${worst}`);
});

test('every bad option is refused in the Rust words', () => {
  for (const e of golden.errors) {
    const want = e.error.replaceAll('nyquist.filters()', 'filters()');
    assert.throws(() => resolveKernel(e.name, e.params), { message: want }, `${e.name} ${JSON.stringify(e.params)}`);
  }
});

test('polar kernels are refused in words', () => {
  for (const name of ['ewa-lanczos', 'EWA_LanczosSharp', 'ewa-robidoux']) {
    assert.throws(() => resolveKernel(name), { message: POLAR_REFUSED }, name);
  }
  assert.throws(() => resolveKernel('lanczos3', { polar: true }), { message: POLAR_REFUSED });
  assert.match(POLAR_REFUSED, /polar filters \(ewa-…\) are not in the web package/);
});

test('gpuTables packs negative firsts as i32 bits, counts, offsets and f32 weights', () => {
  const k = resolveKernel('lanczos3');
  const t = weightTable(k, { n_in: 8, n_out: 8, shift: 0.25 }, 'reflect');
  assert.ok(t.rows[0].first < 0, 'reflect keeps outside taps');
  const g = gpuTables(t);
  assert.equal(g.taps.length, t.rows.length * 4);
  t.rows.forEach((r, i) => {
    assert.equal(g.taps[i * 4] | 0, r.first, `row ${i} first`);
    assert.deepEqual([...g.taps.subarray(i * 4 + 1, i * 4 + 4)], [r.count, r.offset, 0], `row ${i}`);
  });
  assert.equal(g.taps[0], 2 ** 32 + t.rows[0].first, 'two\'s complement bits');
  assert.deepEqual([...g.weights.subarray(0, t.weights.length)], [...t.weights].map(Math.fround));
});

test('gpuTables pads the weights to at least four', () => {
  const t = weightTable(resolveKernel('nearest'), { n_in: 1, n_out: 1 }, 'clamp');
  assert.deepEqual([...gpuTables(t).weights], [1, 0, 0, 0]);
});

test('edge modes have the Rust names, spellings and index maps', () => {
  assert.deepEqual(EDGES, ['renormalise', 'clamp', 'reflect', 'wrap', 'zero']);
  assert.equal(parseEdge('Renormalize'), 'renormalise');
  assert.equal(parseEdge('mirror'), 'reflect');
  assert.equal(parseEdge('periodic'), 'wrap');
  assert.throws(() => parseEdge('repeat'), { message: "edge must be renormalise, clamp, reflect, wrap or zero, got 'repeat'" });
  assert.deepEqual(EDGES.map(edgeCode), [0, 1, 2, 3, 0]);
  assert.deepEqual([-1, -2, 5, 6].map((j) => mapEdge('reflect', j, 5)), [0, 1, 4, 3]);
  assert.equal(mapEdge('wrap', -1, 5), 4);
  assert.equal(mapEdge('clamp', -3, 5), 0);
});

test('bad axes are refused in the Rust words', () => {
  const k = resolveKernel('mitchell');
  assert.throws(() => weightTable(k, { n_in: 0, n_out: 3 }), { message: 'axis length must be at least 1 (input 0, output 3)' });
  assert.throws(() => weightTable(k, { n_in: 4, n_out: 3, crop_len: 0 }),
    { message: 'crop/shift must be finite with a positive length (start 0, length 0, shift 0)' });
  assert.throws(() => weightTable(k, { n_in: 4, n_out: 3, shift: NaN }),
    { message: 'crop/shift must be finite with a positive length (start 0, length 4, shift NaN)' });
  assert.throws(() => weightTable(k, { n_in: 4, n_out: 1, crop_len: 1e7 }),
    { message: 'a row would need 40000002 taps (limit 16777216): the downscale ratio is too large for this filter' });
});

test('the filter list holds every separable name and no polar preset', () => {
  const names = filters().map((f) => f.name);
  for (const n of ['cubic', 'lanczos2', 'welch', 'jinc', 'mks2021', 'lanczossharp', 'mitchell-clamp']) {
    assert.ok(names.includes(n), n);
  }
  assert.ok(!names.some((n) => n.startsWith('ewa-')));
  for (const f of filters()) {
    for (const name of [f.name, ...f.aliases]) {
      assert.doesNotThrow(() => resolveKernel(name), name);
    }
  }
});

test('names are read case-insensitively with _ as -, and no name means mitchell', () => {
  assert.equal(resolveKernel('Catmull_Rom').label, 'cubic(B=0,C=0.5)');
  assert.equal(resolveKernel(undefined).label, 'cubic(B=0.3333,C=0.3333)');
  assert.equal(resolveKernel(null, { a: -0.75 }).label, 'cubic(B=0,C=0.75)');
  assert.equal(resolveKernel('lanczossharp').label, 'lanczos3[blur=0.9813]');
  assert.throws(() => resolveKernel('ewa-lanczossharpp'), { message: /did you mean 'ewa-lanczossharp'/ });
});

test('the filter table, its aliases and the separable presets are the Rust ones, word for word', () => {
  const js = new Map(filters().map((f) => [f.name, f]));
  const seen = new Set();
  for (const row of golden.filters) {
    for (const name of row.name.split(', ')) {
      const f = js.get(name);
      assert.ok(f, `${name} is missing from filters()`);
      assert.equal(f.about, row.about, name);
      assert.equal(f.params, row.params, name);
      seen.add(name);
    }
  }
  for (const [alias, name] of golden.aliases) {
    assert.ok(js.get(name)?.aliases.includes(alias), `${alias} is not an alias of ${name}`);
    assert.doesNotThrow(() => resolveKernel(alias), alias);
  }
  for (const p of golden.presets) {
    assert.equal(js.get(p.name)?.about, p.about, p.name);
    seen.add(p.name);
  }
  assert.deepEqual([...js.keys()].filter((n) => !seen.has(n)), [], 'filters() lists names Rust does not');
});

test('gpuBlockTables packs four outputs over their common span, with zero weights outside each one\'s taps', () => {
  const t = weightTable(resolveKernel('lanczos3'), { n_in: 10, n_out: 6 }, 'clamp');
  const b = gpuBlockTables(t, true);
  assert.equal(b.taps.length, 8); // two blocks
  for (let blk = 0; blk < 2; blk++) {
    const [first, count, offset, ref] = b.taps.subarray(4 * blk, 4 * blk + 4);
    const rows = t.rows.slice(4 * blk, 4 * blk + 4);
    assert.equal(first | 0, Math.min(...rows.map((r) => r.first)));
    assert.equal(count, Math.max(...rows.map((r) => r.first + r.count)) - (first | 0));
    assert.ok(rows.every((r) => (ref | 0) >= r.first && (ref | 0) < r.first + r.count), 'every output reads the reference');
    for (let k = 0; k < rows.length; k++) {
      for (let x = first | 0; x < (first | 0) + count; x++) {
        const r = rows[k];
        const inside = x >= r.first && x < r.first + r.count;
        const want = inside ? Math.fround(t.weights[r.offset + x - r.first]) : 0;
        assert.equal(b.weights[4 * (offset + x - (first | 0)) + k], want);
      }
    }
  }
  // A strong box shrink leaves the outputs of a block no common pixel.
  const box = weightTable(resolveKernel('box'), { n_in: 60, n_out: 3 }, 'renormalise');
  assert.equal(gpuBlockTables(box, true), null);
  assert.notEqual(gpuBlockTables(box, false), null);
});
