// SPDX-License-Identifier: MIT OR Apache-2.0
// Headless Chromium on SwiftShader's WebGPU, driven by puppeteer-core: the
// one launcher of the browser tests and the bench.
import { existsSync } from 'node:fs';
import { fileURLToPath, pathToFileURL } from 'node:url';
import puppeteer from 'puppeteer-core';

export const WEB = fileURLToPath(new URL('..', import.meta.url));

/** Chromium's flags for WebGPU on SwiftShader, and quiet on a closed network. */
export const FLAGS = [
  '--enable-unsafe-webgpu',
  '--use-webgpu-adapter=swiftshader',
  '--enable-features=Vulkan',
  '--use-vulkan=swiftshader',
  '--use-angle=swiftshader',
  '--no-sandbox',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--allow-file-access-from-files',
];

/** Launches Debian's Chromium (CHROMIUM overrides the path). */
export async function launch() {
  const executablePath = process.env.CHROMIUM ?? '/usr/bin/chromium';
  if (!existsSync(executablePath)) {
    throw new Error(`${executablePath} is missing: make test installs Debian's chromium (or set CHROMIUM)`);
  }
  return puppeteer.launch({ executablePath, headless: true, args: FLAGS, protocolTimeout: 600_000 });
}

/** A page of web/ opened from its file:// URL (a secure context), its console errors collected. */
export async function open(browser, file) {
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  await page.goto(pathToFileURL(`${WEB}/${file}`).href);
  return { page, errors };
}
