// SPDX-License-Identifier: MIT OR Apache-2.0
// The TypeScript types (src/index.d.ts) compile with the README's example
// under strict mode, against @webgpu/types.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';

test('the types compile with the README example under strict TypeScript', () => {
  const web = fileURLToPath(new URL('..', import.meta.url));
  const r = spawnSync(process.execPath, ['node_modules/typescript/bin/tsc', '-p', 'test/types/tsconfig.json'], { cwd: web, encoding: 'utf8' });
  assert.equal(r.status, 0, `tsc: ${r.stdout}${r.stderr}`);
});
