// SPDX-License-Identifier: MIT OR Apache-2.0
// `make web-bench`: nyquist-webgpu against pica (js, wasm and ww features)
// in one headless Chromium run, 6000x4000 -> 360x240 and 3000x2000 -> 50 %,
// from an ImageBitmap to pixels the page can read; medians of RUNS (5).
import { launch, open } from '../test/chromium.mjs';

const runs = Number(process.env.RUNS ?? 5);
const browser = await launch();
try {
  const { page, errors } = await open(browser, 'bench/index.html');
  const r = await page.evaluate((n) => runBench(n), runs);
  if (errors.length) throw new Error(errors.join('\n'));
  console.log(`adapter: ${r.adapter} (Chromium, SwiftShader), ${r.cores} cores; mks2013, medians of ${runs} runs, ms`);
  console.log('| job | nyquist-webgpu (stored values) | pica | nyquist ÷ pica (time) | nyquist-webgpu (linear light) | nyquist, bitmap by copyExternalImageToTexture | planning the tables |');
  console.log('|---|---|---|---|---|---|---|');
  for (const x of r.rows) {
    const f = (v) => v.toFixed(1);
    console.log(
      `| ${x.job} | ${f(x.nyquist_stored)} | ${f(x.pica)} | ${(x.nyquist_stored / x.pica).toFixed(2)} | ${f(x.nyquist_linear)} | ${f(x.nyquist_copy)} | ${x.plan_ms.toFixed(2)} |`,
    );
  }
} finally {
  await browser.close();
}
