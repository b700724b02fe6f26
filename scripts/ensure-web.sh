#!/usr/bin/env bash
# Installs what the web package (web/) needs to build and test and is
# missing: node and npm, Debian's chromium (headless, WebGPU on
# SwiftShader), and the npm packages web/package-lock.json pins (esbuild,
# puppeteer-core, pica, typescript and @webgpu/types). Idempotent: does nothing when all of it is there.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

pkgs=()
command -v node >/dev/null || pkgs+=(nodejs)
command -v npm >/dev/null || pkgs+=(npm)
[ -x /usr/bin/chromium ] || pkgs+=(chromium)
if [ ${#pkgs[@]} -gt 0 ]; then
  echo "installing ${pkgs[*]} (for the web package's tests)" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${pkgs[@]}" >/dev/null
fi
if [ ! -e "$root/web/node_modules/.package-lock.json" ] || [ "$root/web/package-lock.json" -nt "$root/web/node_modules/.package-lock.json" ]; then
  echo "installing the web package's npm dependencies into web/node_modules" >&2
  npm ci --prefix "$root/web" --no-audit --no-fund --loglevel=error
fi
/usr/bin/chromium --version >&2
