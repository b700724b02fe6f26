#!/usr/bin/env bash
# Installs what tools/dawn/check.mjs (the Dawn / Tint shader check) needs and
# is missing: node and npm, Mesa's EGL and GL ES (Dawn runs on its GL ES
# backend, surfaceless, on llvmpipe; no GPU needed), and the `webgpu` npm
# package (Dawn's node binding) pinned by tools/dawn/package-lock.json.
# Idempotent: does nothing when all of it is there.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

pkgs=()
command -v node >/dev/null || pkgs+=(nodejs)
command -v npm >/dev/null || pkgs+=(npm)
# libegl1 / libgles2: the GLVND loaders Dawn opens; libegl-mesa0: Mesa's EGL;
# libgl1-mesa-dri: the llvmpipe driver behind it.
for p in libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri; do
  installed "$p" || pkgs+=("$p")
done
if [ ${#pkgs[@]} -gt 0 ]; then
  echo "installing ${pkgs[*]} (for the Dawn shader check)" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${pkgs[@]}" >/dev/null
fi

if [ ! -e "$root/tools/dawn/node_modules/webgpu/package.json" ]; then
  echo "installing the webgpu npm package (Dawn for node) into tools/dawn/node_modules" >&2
  npm ci --prefix "$root/tools/dawn" --no-audit --no-fund --loglevel=error
fi
node -e 'console.error("webgpu (Dawn for node)", require(process.argv[1]).version)' \
  "$root/tools/dawn/node_modules/webgpu/package.json"
