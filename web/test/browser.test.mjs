// SPDX-License-Identifier: MIT OR Apache-2.0
// The package and the page in headless Chromium on SwiftShader's WebGPU:
// parity with `nyquist resize` within 1 LSB, the limits, the errors, and
// the page (load, resize, download, the zone plate, no WebGPU).
// Needs Debian's chromium, web/dist (make web) and the CLI (NYQUIST_BIN,
// else target/debug/nyquist); make test provides all three.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { launch, open, WEB } from './chromium.mjs';
import { readPam, testCard, toRgba, writePam } from './pam.mjs';

const BIN = process.env.NYQUIST_BIN ?? join(WEB, '..', 'target', 'debug', 'nyquist');
let browser;
let harness;
let tmp;

before(async () => {
  assert.ok(existsSync(join(WEB, 'dist', 'nyquist-webgpu.iife.js')), 'web/dist is missing: run make web');
  assert.ok(existsSync(BIN), `${BIN} is missing: build the CLI (cargo build) or set NYQUIST_BIN`);
  tmp = mkdtempSync(join(tmpdir(), 'nyquist-web-'));
  browser = await launch();
  harness = await open(browser, 'test/harness.html');
  const adapter = await harness.page.evaluate(async () => {
    const a = await navigator.gpu?.requestAdapter();
    return a ? `${a.info.vendor} ${a.info.architecture}` : null;
  });
  assert.ok(adapter, 'Chromium offers no WebGPU adapter (SwiftShader): the browser tests cannot run');
});

after(async () => {
  await browser?.close();
  if (tmp) rmSync(tmp, { recursive: true, force: true });
});

/** `nyquist resize` on a PAM of `img` with CLI flags; the output PAM. */
function cli(img, flags) {
  const [src, dst] = [join(tmp, 'in.pam'), join(tmp, 'out.pam')];
  writePam(src, img);
  execFileSync(BIN, ['resize', src, '-o', dst, '--backend', 'cpu', ...flags], { stdio: ['ignore', 'ignore', 'pipe'] });
  return readPam(dst);
}

/** The package on the same image and options, in the page. */
async function web(img, options, how = {}) {
  const { width, height } = img;
  return harness.page.evaluate((w, h, b, o, x) => resizeBytes(w, h, b, o, x), width, height, Array.from(toRgba(img)), options, how);
}

/** The largest difference in 8-bit codes over the channels the CLI wrote. */
function worst(cliOut, webOut) {
  assert.deepEqual([webOut.width, webOut.height], [cliOut.width, cliOut.height]);
  let m = 0;
  const n = cliOut.width * cliOut.height;
  for (let i = 0; i < n; i++) {
    for (let c = 0; c < cliOut.depth; c++) {
      m = Math.max(m, Math.abs(cliOut.data[i * cliOut.depth + c] - webOut.bytes[i * 4 + c]));
    }
  }
  return m;
}

const FAMILIES = ['catmull-rom', 'lanczos3', 'gaussian', 'mks2013'];
const SIZES = [
  ['down', 23, 17],
  ['up', 130, 101],
];

test('the package equals nyquist resize within 1 LSB: four filter families, down and up, both lights, with and without alpha', async () => {
  const report = [];
  for (const depth of [4, 3]) {
    const img = testCard(61, 47, depth, depth);
    for (const filter of FAMILIES) {
      for (const [way, w, h] of SIZES) {
        for (const light of ['linear', 'stored']) {
          const want = cli(img, ['--width', `${w}`, '--height', `${h}`, '--filter', filter, '--light', light]);
          const got = await web(img, { width: w, height: h, filter, light });
          const e = worst(want, got);
          report.push(`${depth === 4 ? 'rgba' : 'rgb'} ${filter} ${way} ${light}: ${e}`);
          assert.ok(e <= 1, `${filter} ${way} ${light} depth ${depth}: ${e} codes from the CLI`);
        }
      }
    }
  }
  console.log(`# worst code differences:\n# ${report.join('\n# ')}`);
});

test('options the CLI takes give its output too: B and C, lobes, a window, edges, a crop and a shift', async () => {
  const img = testCard(40, 33, 4, 7);
  const cases = [
    [{ filter: 'cubic', b: 0.2, c: 0.4, width: 17 }, ['--filter', 'cubic', '--b', '0.2', '--c', '0.4', '--width', '17']],
    [{ filter: 'lanczos', lobes: 5, height: 70 }, ['--filter', 'lanczos', '--lobes', '5', '--height', '70']],
    [{ filter: 'windowed', window: 'kaiser', beta: 4, scale: 0.6 }, ['--filter', 'windowed', '--window', 'kaiser', '--beta', '4', '--scale', '0.6']],
    [{ filter: 'mitchell', edge: 'reflect', width: 25, height: 25 }, ['--edge', 'reflect', '--width', '25', '--height', '25']],
    [{ filter: 'lanczos3', edge: 'wrap', crop: [3.5, 2, 30, 20], shift: [0.25, -0.5], width: 45 }, ['--filter', 'lanczos3', '--edge', 'wrap', '--crop', '3.5,2,30,20', '--shift', '0.25,-0.5', '--width', '45']],
    [{ filter: 'triangle', edge: 'zero', width: 40, height: 20 }, ['--filter', 'triangle', '--edge', 'zero', '--width', '40', '--height', '20']],
    [{ filter: 'lanczossharp', blur: 1.1, alpha: 'none', width: 31 }, ['--filter', 'lanczossharp', '--blur', '1.1', '--alpha', 'none', '--width', '31']],
  ];
  for (const [options, flags] of cases) {
    const e = worst(cli(img, flags), await web(img, options));
    assert.ok(e <= 1, `${JSON.stringify(options)}: ${e} codes from the CLI`);
  }
});

test('the package runs at default limits, with a device that grants more, and in bands where one binding cannot hold the intermediate', async () => {
  const img = testCard(64, 300, 4, 3);
  const options = { width: 50, height: 120, filter: 'lanczos3' };
  const granted = await web(img, options);
  const plain = await web(img, options, { defaultLimits: true });
  // An intermediate of 50 pixels x 20 rows per band: a dozen bands.
  const banded = await web(img, options, { defaultLimits: true, maxMidBytes: 50 * 16 * 20 });
  assert.equal(plain.binding, 128 * 1024 * 1024, 'default limits give a 128 MiB storage binding');
  assert.ok(granted.binding >= plain.binding);
  assert.deepEqual(granted.bytes, plain.bytes);
  assert.deepEqual(banded.bytes, plain.bytes);
  assert.ok(worst(cli(img, ['--width', '50', '--height', '120', '--filter', 'lanczos3']), plain) <= 1);
});

test('both horizontal kernels, per output and four outputs at a time, give the CLI output within 1 LSB', async () => {
  const img = testCard(61, 47, 4, 13);
  for (const [w, h, filter, edge] of [[23, 17, 'lanczos3', 'renormalise'], [130, 101, 'catmull-rom', 'reflect'], [10, 9, 'mks2021', 'zero'], [2, 40, 'mitchell', 'wrap']]) {
    const want = cli(img, ['--width', `${w}`, '--height', `${h}`, '--filter', filter, '--edge', edge]);
    for (const kernel of ['plain', 'block']) {
      const e = worst(want, await web(img, { width: w, height: h, filter, edge }, { kernel }));
      assert.ok(e <= 1, `${filter} ${w}x${h} ${edge} ${kernel}: ${e} codes from the CLI`);
    }
  }
  // A box shrinking 61 -> 3 leaves each block's outputs no common pixel: block is refused in words, auto runs plain.
  const e = await harness.page.evaluate(async (b) => {
    try {
      await resizeBytes(61, 47, b, { width: 3, height: 3, filter: 'box' }, { kernel: 'block' });
      return null;
    } catch (err) {
      return err.message;
    }
  }, Array.from(img.data));
  assert.match(e ?? '', /shares no input pixel/);
  const auto = await web(img, { width: 3, height: 3, filter: 'box' });
  assert.ok(worst(cli(img, ['--width', '3', '--height', '3', '--filter', 'box']), auto) <= 1);
});

test('every kind of source gives the same bytes: ImageData, ImageBitmap, canvas and textures in either sRGB-ness', async () => {
  // Opaque: a 2-D canvas holds premultiplied colour, exact only where alpha is 1.
  const img = testCard(37, 29, 3, 11);
  for (const light of ['linear', 'stored']) {
    const options = { width: 20, height: 41, filter: 'lanczos3', light };
    const all = await harness.page.evaluate((w, h, b, o) => resizeEverySource(w, h, b, o), img.width, img.height, Array.from(toRgba(img)), options);
    for (const [name, bytes] of Object.entries(all)) {
      assert.deepEqual(bytes, all.imagedata, `${light}: ${name} differs from ImageData`);
    }
  }
  // With alpha, the bitmap (premultiplyAlpha: 'none') is exact too.
  const rgba = testCard(37, 29, 4, 12);
  const all = await harness.page.evaluate((w, h, b, o) => resizeEverySource(w, h, b, o), rgba.width, rgba.height, Array.from(rgba.data), { width: 20, filter: 'mitchell' });
  for (const name of ['bitmap', 'bitmap by copy', 'bitmap by frame', 'texture rgba8unorm', 'texture rgba8unorm-srgb']) {
    assert.deepEqual(all[name], all.imagedata, `alpha: ${name} differs from ImageData`);
  }
});

test('bad options throw the CLI words, and what the device refuses comes back as an Error', async () => {
  const cases = [
    [{ width: 10, filter: 'lanczoz' }, "unknown filter 'lanczoz'; did you mean 'lanczos'?"],
    [{ width: 10, filter: 'lanczos', b: 0.3 }, "b does not apply to filter='lanczos'"],
    [{ width: 0 }, 'width must be a positive integer, got 0'],
    [{}, 'give the output size'],
    [{ width: 10, light: 'lin' }, "unknown light 'lin'"],
    [{ width: 10, edge: 'mirrorr' }, 'edge must be'],
    [{ width: 10, filter: 'ewa-lanczos' }, 'polar'],
    [{ width: 10, widht: 3 }, "unknown option 'widht'"],
  ];
  for (const [options, words] of cases) {
    const e = await harness.page.evaluate((o) => resizeError(o), options);
    assert.ok(e && e.includes(words), `${JSON.stringify(options)}: got ${e}`);
  }
  // Sizes past the device and textures it cannot read say so.
  const big = await harness.page.evaluate(() => resizeError({ width: 4, height: 9000 }));
  assert.match(big ?? '', /the output is 4x9000, past this device's texture limit of 8192/);
  const usage = { TEXTURE_BINDING: 4, COPY_SRC: 1 };
  const unreadable = await harness.page.evaluate((u) => textureError('rgba8unorm', u, { width: 4 }), 0);
  assert.match(unreadable ?? '', /needs TEXTURE_BINDING/);
  const uncopyable = await harness.page.evaluate((u) => textureError('rgba8unorm', u, { width: 4 }), usage.TEXTURE_BINDING);
  assert.match(uncopyable ?? '', /needs COPY_SRC usage for linear light/);
  const fine = await harness.page.evaluate((u) => textureError('rgba8unorm', u, { width: 4, light: 'stored' }), usage.TEXTURE_BINDING);
  assert.equal(fine, null, 'a stored-light job reads an rgba8unorm texture as it is');
  // What only the device finds (a destroyed texture) comes back as an Error too.
  const gone = await harness.page.evaluate((u) => textureError('rgba8unorm', u, { width: 4, light: 'stored' }, true), usage.TEXTURE_BINDING);
  assert.match(gone ?? '', /WebGPU refused the resize: /);
});

/** The page, once it has its device and listeners. */
async function openPage() {
  const p = await open(browser, 'index.html');
  await p.page.waitForFunction(() => document.querySelector('#status')?.textContent.startsWith('ready'));
  return p;
}

/** The page with a test card chosen in its file input. */
async function pageWithImage() {
  const p = await openPage();
  const png = join(tmp, 'card.png');
  // The page reads real files: a PNG the CLI writes from the card.
  const src = join(tmp, 'card.pam');
  writePam(src, testCard(120, 90, 4, 5));
  execFileSync(BIN, ['resize', src, '-o', png, '--scale', '1']);
  const input = await p.page.$('#file');
  await input.uploadFile(png);
  await p.page.waitForFunction(() => document.querySelector('#status').textContent.includes('resized'), { timeout: 120_000 });
  return p;
}

test('the page loads, resizes a chosen image beside the original, splits two filters and downloads a PNG', async () => {
  const { page, errors } = await pageWithImage();
  const sizes = await page.evaluate(() => [...document.querySelectorAll('canvas.result')].map((c) => [c.width, c.height]));
  assert.ok(sizes.length >= 1 && sizes[0][0] > 0, `result canvases: ${JSON.stringify(sizes)}`);
  // The split view: a second filter's result beside the first.
  await page.select('#filter-b', 'box');
  await page.click('#split');
  await page.waitForFunction(() => document.querySelectorAll('canvas.result').length === 2 && document.querySelector('#status').textContent.includes('resized'), { timeout: 120_000 });
  const dir = mkdtempSync(join(tmp, 'dl-'));
  const cdp = await page.createCDPSession();
  await cdp.send('Browser.setDownloadBehavior', { behavior: 'allow', downloadPath: dir });
  await page.click('#download');
  let files = [];
  for (let i = 0; i < 100 && files.length === 0; i++) {
    await new Promise((r) => setTimeout(r, 100));
    files = readdirSync(dir).filter((f) => f.endsWith('.png'));
  }
  assert.equal(files.length, 1, `downloads: ${readdirSync(dir)}`);
  const head = readFileSync(join(dir, files[0])).subarray(0, 8);
  assert.deepEqual([...head], [137, 80, 78, 71, 13, 10, 26, 10], 'the download is a PNG');
  assert.deepEqual(errors, []);
});

test('the zone plate responds to B and C', async () => {
  const { page, errors } = await openPage();
  await page.click('#mode-zoneplate');
  const pixels = async () => {
    await page.waitForFunction(() => document.querySelector('#status').textContent.includes('zone plate'), { timeout: 120_000 });
    return page.evaluate(() => {
      const c = document.querySelector('#zoneplate');
      return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data.filter((_, i) => i % 4 === 0));
    });
  };
  const first = await pixels();
  await page.evaluate(() => {
    document.querySelector('#status').textContent = '';
    const b = document.querySelector('#zp-b');
    b.value = '1';
    b.dispatchEvent(new Event('input', { bubbles: true }));
  });
  const blurred = await pixels();
  assert.equal(first.length, blurred.length);
  const changed = first.filter((v, i) => Math.abs(v - blurred[i]) > 8).length;
  assert.ok(changed > first.length / 20, `B = 1 changed ${changed} of ${first.length} pixels`);
  // B-spline blur lowers the contrast of the fine rings near the corners.
  const spread = (a) => Math.max(...a) - Math.min(...a);
  assert.ok(spread(first.slice(0, 2000)) >= spread(blurred.slice(0, 2000)));
  assert.deepEqual(errors, []);
});

test('without WebGPU the page says so in words', async () => {
  const page = await browser.newPage();
  await page.evaluateOnNewDocument(() => Object.defineProperty(navigator, 'gpu', { value: undefined }));
  await page.goto(new URL('index.html', `file://${WEB}/`).href);
  await page.waitForFunction(() => document.querySelector('#status').textContent.length > 0);
  const text = await page.evaluate(() => document.querySelector('#status').textContent);
  assert.match(text, /no WebGPU/);
  const visible = await page.evaluate(() => getComputedStyle(document.querySelector('#status')).display !== 'none');
  assert.ok(visible);
  writeFileSync(join(tmp, 'ok'), '');
});
