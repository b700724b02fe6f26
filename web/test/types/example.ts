// SPDX-License-Identifier: MIT OR Apache-2.0
// The README's example, type-checked against src/index.d.ts (make web-test).
import { createResizer, requestDevice, resolveKernel, weightTable, type ResizeOptions } from '../../src/index.js';

export async function example(file: Blob): Promise<Blob> {
  const device = await requestDevice();
  const resizer = createResizer(device);
  const bitmap = await createImageBitmap(file, { premultiplyAlpha: 'none', colorSpaceConversion: 'none' });
  const options: ResizeOptions = { width: 800, filter: 'lanczos3', light: 'linear', edge: 'clamp', crop: [0, 0, 100, 50] };
  const out = await resizer.resize(bitmap, options);
  const texture: GPUTexture = out.texture;
  const pixels: ImageData = await out.toImageData();
  const table = weightTable(resolveKernel('mitchell', { b: 0.3 }), { n_in: 100, n_out: 40 }, 'reflect');
  console.log(texture.width, pixels.width, table.rows[0].first, resizer.maxMidBytes);
  return out.toBlob();
}
