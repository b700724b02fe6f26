// SPDX-License-Identifier: MIT OR Apache-2.0
// `make web`: bundles src/ with the exported shaders (../shaders/*.wgsl,
// inlined as text) into dist/: an ES module for bundlers and a classic
// script (global `nyquist`) that a page opened from a file can load.
import { build } from 'esbuild';

const common = { entryPoints: ['src/index.js'], bundle: true, loader: { '.wgsl': 'text' }, target: 'es2022', logLevel: 'warning' };
await build({ ...common, format: 'esm', outfile: 'dist/nyquist-webgpu.js' });
await build({ ...common, format: 'iife', globalName: 'nyquist', outfile: 'dist/nyquist-webgpu.iife.js' });
console.error('web/dist: nyquist-webgpu.js (ES module), nyquist-webgpu.iife.js (global nyquist)');
