// SPDX-License-Identifier: MIT OR Apache-2.0
// `make web-bench`: nyquist-webgpu against pica (js, wasm and ww features)
// in one headless Chromium run, 6000x4000 -> 360x240 and 3000x2000 -> 50 %,
// from an ImageBitmap to pixels the page can read; medians of RUNS (5).
import { launch, open } from '../test/chromium.mjs';

const runs = Number(process.env.RUNS ?? 5);
const browser = await launch();
try {
  const { page, errors } = await open(browser, 'bench/index.html');
  // JOBS=WxH:wxh,... adds jobs (say, an upscale) to the two.
  const extra = (process.env.JOBS ?? '').split(',').filter(Boolean).map((j) => j.split(/[x:]/).map(Number));
  const jobs = [[6000, 4000, 360, 240], [3000, 2000, 1500, 1000], ...extra];
  const r = await page.evaluate((n, j) => runBench(n, j), runs, jobs);
  if (errors.length) throw new Error(errors.join('\n'));
  console.log(`adapter: ${r.adapter} (Chromium, SwiftShader), ${r.cores} cores; mks2013, medians of ${runs} runs, ms`);
  console.log(
    '| job | nyquist-webgpu (stored values) | pica | nyquist ÷ pica (time) | nyquist-webgpu (linear light) | nyquist, bitmap by copyExternalImageToTexture | nyquist, per-output horizontal pass | planning the tables |',
  );
  console.log('|---|---|---|---|---|---|---|---|');
  for (const x of r.rows) {
    const f = (v) => v.toFixed(1);
    console.log(
      `| ${x.job} | ${f(x.nyquist_stored)} | ${f(x.pica)} | ${(x.nyquist_stored / x.pica).toFixed(2)} | ${f(x.nyquist_linear)} | ${f(x.nyquist_copy)} | ${f(x.nyquist_plain)} | ${x.plan_ms.toFixed(2)} |`,
    );
  }
} finally {
  await browser.close();
}
