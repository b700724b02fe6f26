// check.mjs: validates WGSL shaders with Dawn (Tint) through the `webgpu`
// npm package (Dawn's node binding), with no GPU needed.
// SPDX-License-Identifier: MIT OR Apache-2.0
//
// Usage (from the repository root):
//   node tools/dawn/check.mjs MANIFEST.json [--backend=B[:LEVEL]]... [--limits=K,K]
//
// MANIFEST.json:
//   {"shaders":[{"name":"resample","file":"shaders/resample.wgsl",
//     "entry_points":["resample_h","resample_v"],
//     "variants":[{"label":"defaults","constants":{}},
//                 {"label":"EDGE=3","constants":{"EDGE":3}}]}]}
//   File paths are relative to the current directory (the repository root).
//   Bool overrides are given as 0 / 1 numbers (WebGPU's `constants` record
//   takes only numbers).
//
// For each backend, each shader: create the module (its getCompilationInfo
// errors are failures), then for each entry point x variant create a compute
// pipeline (layout 'auto') inside validation and internal error scopes, once
// per limits kind:
//   default  WebGPU's default (core) limits: on a core adapter a device
//            requested with no requiredLimits; on a compatibility adapter
//            (whose no-requiredLimits device has the lower compatibility
//            defaults) the core defaults requested explicitly
//   adapter  requiredLimits = every numeric limit of the adapter
//   compat   (only when asked for) a compatibility-mode device requested
//            with no requiredLimits: the compatibility defaults
// Backends (--backend, repeatable; default both of these, one after the other):
//   opengles[:compatibility]  Dawn's GL ES backend (Mesa, surfaceless EGL):
//            Tint also translates each pipeline to GLSL and the driver
//            compiles it; compatibility mode's extra rules apply
//   null[:core]  Dawn's null backend: core WebGPU (no compatibility rules);
//            Tint parses, resolves and validates, and runs its null writer
//            (override substitution, workgroup size checks), no driver. Its
//            adapter's limits are WebGPU's defaults, so limits=adapter is
//            skipped there.
//   Any other Dawn backend name works too (vulkan, opengl, ...).
//
// Prints one line per failure, then "dawn: N pipelines checked, M failed".
// Exit status: 0 all valid, 1 some failure, 2 no Dawn / no adapter / bad usage.

import fs from 'node:fs';
import path from 'node:path';

const USAGE =
  'usage: node tools/dawn/check.mjs MANIFEST.json [--backend=opengles[:compatibility]|null[:core]|...]... ' +
  '[--limits=default,adapter,compat]';

function die(code, msg) {
  console.error(`dawn: ${msg}`);
  process.exit(code);
}

// WebGPU's default limits (the spec's "default" column, core feature level).
const CORE_DEFAULT_LIMITS = {
  maxTextureDimension1D: 8192,
  maxTextureDimension2D: 8192,
  maxTextureDimension3D: 2048,
  maxTextureArrayLayers: 256,
  maxBindGroups: 4,
  maxBindGroupsPlusVertexBuffers: 24,
  maxBindingsPerBindGroup: 1000,
  maxDynamicUniformBuffersPerPipelineLayout: 8,
  maxDynamicStorageBuffersPerPipelineLayout: 4,
  maxSampledTexturesPerShaderStage: 16,
  maxSamplersPerShaderStage: 16,
  maxStorageBuffersPerShaderStage: 8,
  maxStorageBuffersInVertexStage: 8,
  maxStorageBuffersInFragmentStage: 8,
  maxStorageTexturesPerShaderStage: 4,
  maxStorageTexturesInVertexStage: 4,
  maxStorageTexturesInFragmentStage: 4,
  maxUniformBuffersPerShaderStage: 12,
  maxUniformBufferBindingSize: 65536,
  maxStorageBufferBindingSize: 134217728,
  minUniformBufferOffsetAlignment: 256,
  minStorageBufferOffsetAlignment: 256,
  maxVertexBuffers: 8,
  maxBufferSize: 268435456,
  maxVertexAttributes: 16,
  maxVertexBufferArrayStride: 2048,
  maxInterStageShaderVariables: 16,
  maxColorAttachments: 8,
  maxColorAttachmentBytesPerSample: 32,
  maxComputeWorkgroupStorageSize: 16384,
  maxComputeInvocationsPerWorkgroup: 256,
  maxComputeWorkgroupSizeX: 256,
  maxComputeWorkgroupSizeY: 256,
  maxComputeWorkgroupSizeZ: 64,
  maxComputeWorkgroupsPerDimension: 65535,
};

// ---- arguments and manifest ------------------------------------------------

const args = process.argv.slice(2);
const manifestPath = args.find((a) => !a.startsWith('--'));
if (!manifestPath) die(2, USAGE);
const backends = [];
let limitKinds = ['default', 'adapter'];
for (const a of args) {
  if (!a.startsWith('--')) continue;
  const [k, v] = a.slice(2).split('=', 2);
  if (k === 'backend' && v) {
    const [name, level] = v.split(':');
    backends.push({ name, level: level || (name === 'null' ? 'core' : 'compatibility') });
  } else if (k === 'limits' && v) {
    limitKinds = v.split(',');
    for (const kind of limitKinds) {
      if (!['default', 'adapter', 'compat'].includes(kind)) die(2, `unknown limits kind '${kind}'\n${USAGE}`);
    }
  } else {
    die(2, `unknown option ${a}\n${USAGE}`);
  }
}
if (backends.length === 0) {
  backends.push({ name: 'opengles', level: 'compatibility' }, { name: 'null', level: 'core' });
}

let manifest;
try {
  manifest = JSON.parse(fs.readFileSync(manifestPath, 'utf8'));
} catch (e) {
  die(2, `cannot read manifest ${manifestPath}: ${e.message}`);
}
if (!Array.isArray(manifest.shaders)) die(2, `${manifestPath}: no "shaders" array`);
for (const s of manifest.shaders) {
  if (typeof s.name !== 'string' || typeof s.file !== 'string' || !Array.isArray(s.entry_points)) {
    die(2, `${manifestPath}: each shader needs "name", "file" and "entry_points"`);
  }
  if (!Array.isArray(s.variants) || s.variants.length === 0) s.variants = [{ label: 'defaults', constants: {} }];
  for (const v of s.variants) {
    v.label ??= JSON.stringify(v.constants ?? {});
    v.constants ??= {};
    for (const [name, value] of Object.entries(v.constants)) {
      if (typeof value === 'boolean') v.constants[name] = value ? 1 : 0;
      else if (typeof value !== 'number') die(2, `${manifestPath}: ${s.name} ${v.label}: constant ${name} is not a number`);
    }
  }
}

// ---- Dawn ------------------------------------------------------------------

// Mesa's EGL needs no display server with this platform (read when Dawn opens EGL).
process.env.EGL_PLATFORM ??= 'surfaceless';

let webgpu;
try {
  webgpu = await import('webgpu');
} catch (e) {
  die(
    2,
    `cannot load the 'webgpu' npm package (Dawn for node): ${e.message.split('\n')[0]}\n` +
      'dawn: install it with scripts/install-test-deps.sh (or: bash scripts/ensure-dawn.sh)',
  );
}
Object.assign(globalThis, webgpu.globals);

const oneLine = (msg) =>
  String(msg)
    .split('\n')
    .map((l) => l.trim())
    .filter((l) => l !== '')
    .join(' | ');

let checked = 0; // pipelines
let failed = 0; // pipelines
let moduleFailures = 0;
const report = (what, msg) => console.log(`FAIL ${what}: ${oneLine(msg)}`);
const fail = (what, msg) => {
  failed++;
  report(what, msg);
};

async function requestDevice(adapter, kind) {
  const desc = {};
  if (kind === 'adapter') {
    desc.requiredLimits = {};
    for (const k in adapter.limits) {
      if (typeof adapter.limits[k] === 'number') desc.requiredLimits[k] = adapter.limits[k];
    }
  } else if (kind === 'default' && !adapter.features.has('core-features-and-limits')) {
    // A compatibility adapter: ask for the core defaults (or the adapter's, where worse).
    desc.requiredLimits = {};
    for (const [k, d] of Object.entries(CORE_DEFAULT_LIMITS)) {
      const a = adapter.limits[k];
      if (typeof a !== 'number') continue;
      desc.requiredLimits[k] = k.startsWith('min') ? Math.max(d, a) : Math.min(d, a);
      if (desc.requiredLimits[k] !== d) console.log(`note: adapter limit ${k} = ${a} is below the WebGPU default ${d}`);
    }
  }
  const device = await adapter.requestDevice(desc);
  device.lost.then((info) => {
    if (info.reason !== 'destroyed') console.log(`note: device (${kind}) lost: ${oneLine(info.message)}`);
  });
  device.onuncapturederror = (ev) => console.log(`note: uncaptured error (${kind}): ${oneLine(ev.error.message)}`);
  return device;
}

async function checkShader(device, tag, shader) {
  let source;
  try {
    source = fs.readFileSync(shader.file, 'utf8');
  } catch (e) {
    checked += shader.entry_points.length * shader.variants.length;
    failed += shader.entry_points.length * shader.variants.length;
    moduleFailures++;
    report(`shader=${shader.name} module ${tag}`, `cannot read ${shader.file}: ${e.message}`);
    return;
  }
  device.pushErrorScope('validation');
  const module = device.createShaderModule({ label: shader.name, code: source });
  const moduleError = await device.popErrorScope();
  const info = await module.getCompilationInfo();
  const errors = info.messages.filter((m) => m.type === 'error');
  for (const m of info.messages) {
    const where = `${shader.file}:${m.lineNum}:${m.linePos}`;
    if (m.type === 'error') report(`shader=${shader.name} module ${tag}`, `${where}: error: ${m.message}`);
    else console.log(`${m.type}: shader=${shader.name} ${tag}: ${where}: ${oneLine(m.message)}`);
  }
  if (moduleError && errors.length === 0) report(`shader=${shader.name} module ${tag}`, moduleError.message);
  const moduleBad = errors.length > 0 || moduleError !== null;
  if (moduleBad) moduleFailures++;

  for (const entryPoint of shader.entry_points) {
    for (const variant of shader.variants) {
      checked++;
      const what = `shader=${shader.name} entry=${entryPoint} variant=${variant.label} ${tag}`;
      if (moduleBad) {
        fail(what, 'the shader module has errors (above)');
        continue;
      }
      device.pushErrorScope('internal');
      device.pushErrorScope('validation');
      let thrown = null;
      try {
        device.createComputePipeline({
          label: `${shader.name}:${entryPoint}:${variant.label}`,
          layout: 'auto',
          compute: { module, entryPoint, constants: variant.constants },
        });
      } catch (e) {
        thrown = e;
      }
      const validation = await device.popErrorScope();
      const internal = await device.popErrorScope();
      const msgs = [];
      if (thrown) msgs.push(`exception: ${thrown.message}`);
      if (validation) msgs.push(validation.message);
      if (internal) msgs.push(`internal error: ${internal.message}`);
      if (msgs.length) fail(what, msgs.join(' | '));
    }
  }
}

function adapterHasDefaultLimits(adapter) {
  return Object.entries(CORE_DEFAULT_LIMITS).every(([k, d]) => adapter.limits[k] === undefined || adapter.limits[k] === d);
}

async function getAdapter(gpu, backend) {
  let adapter = null;
  try {
    adapter = await gpu.requestAdapter({ featureLevel: backend.level });
  } catch (e) {
    die(2, `requestAdapter failed on backend ${backend.name} (${backend.level}): ${e.message}`);
  }
  if (!adapter) {
    die(
      2,
      `no ${backend.level} adapter on Dawn's ${backend.name} backend: nothing was checked.` +
        (backend.name === 'opengles'
          ? '\ndawn: the GL ES backend needs Mesa EGL/GLES (libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri: ' +
            `scripts/ensure-dawn.sh) and EGL_PLATFORM=surfaceless (it is '${process.env.EGL_PLATFORM}')`
          : ''),
    );
  }
  return adapter;
}

const started = Date.now();
for (const backend of backends) {
  const gpu = webgpu.create([`backend=${backend.name}`]);
  const first = await getAdapter(gpu, backend);
  const core = first.features.has('core-features-and-limits');
  console.log(
    `dawn: backend ${backend.name}, ${core ? 'core' : 'compatibility'} adapter: ` +
      `${first.info.description || first.info.device || first.info.vendor || '(unnamed)'}`,
  );
  let adapter = first;
  for (const kind of limitKinds) {
    if (kind === 'compat' && core) {
      console.log(`note: limits=compat skipped on the ${backend.name} backend: its adapter is a core one`);
      continue;
    }
    if (kind === 'adapter' && core && limitKinds.includes('default') && adapterHasDefaultLimits(first)) {
      console.log(`note: limits=adapter skipped on the ${backend.name} backend: its adapter's limits are WebGPU's defaults`);
      continue;
    }
    // An adapter makes one device: ask for a fresh one for each.
    adapter ??= await getAdapter(gpu, backend);
    let device;
    try {
      device = await requestDevice(adapter, kind);
    } catch (e) {
      die(2, `requestDevice (${kind} limits) failed on backend ${backend.name}: ${e.message}`);
    }
    adapter = null;
    const tag = `limits=${kind} backend=${backend.name}`;
    for (const shader of manifest.shaders) await checkShader(device, tag, shader);
    device.destroy();
  }
}
const seconds = ((Date.now() - started) / 1000).toFixed(1);
if (moduleFailures > 0) console.log(`dawn: ${moduleFailures} shader module(s) failed to compile`);
console.log(`dawn: took ${seconds} s`);
console.log(`dawn: ${checked} pipelines checked, ${failed} failed`);
process.exit(failed > 0 || moduleFailures > 0 ? 1 : 0);
