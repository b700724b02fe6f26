#!/usr/bin/env bash
# Installs what `make test` needs and is missing: a Vulkan driver (lavapipe),
# ImageMagick (the `convert` peer), Pillow from PyPI (the Python peer), and
# spirv-val and glslangValidator (which check the exported shaders), and Xvfb
# for the viewer test.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
bash "$here/ensure-vulkan.sh"

pkgs=()
if ! (command -v convert >/dev/null && convert -version 2>/dev/null | grep -q ImageMagick); then
  pkgs+=(imagemagick)
fi
command -v python3 >/dev/null || pkgs+=(python3)
# A CMYK ICC profile (ghostscript's), read by the CMYK JPEG tests from the
# system: none of the free profile packages holds one.
[ -e /usr/share/color/icc/ghostscript/default_cmyk.icc ] || pkgs+=(libgs-common)
command -v spirv-val >/dev/null || pkgs+=(spirv-tools)
command -v glslangValidator >/dev/null || pkgs+=(glslang-tools)
# The viewer test runs a real window under Xvfb; X11 client libraries come with it.
command -v xvfb-run >/dev/null || pkgs+=(xvfb xauth)
[ -e /usr/lib/x86_64-linux-gnu/libxkbcommon-x11.so.0 ] || ldconfig -p | grep -q libxkbcommon-x11 || pkgs+=(libxkbcommon-x11-0)
if ! python3 -m pip --version >/dev/null 2>&1; then
  pkgs+=(python3-pip)
fi
if [ ${#pkgs[@]} -gt 0 ]; then
  echo "installing ${pkgs[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${pkgs[@]}" >/dev/null
fi
if ! python3 -c "import PIL" 2>/dev/null; then
  echo "installing Pillow from PyPI for $(command -v python3)" >&2
  # Debian's own Python refuses pip installs without this flag (PEP 668).
  python3 -m pip install --quiet pillow 2>/dev/null \
    || python3 -m pip install --quiet --break-system-packages pillow
fi
python3 -c "import PIL; print('Pillow', PIL.__version__)" >&2
convert -version | head -1 >&2
# The Dawn (Tint) check of the shaders: node, Mesa EGL/GL ES and the webgpu npm package.
bash "$here/ensure-dawn.sh"
# The web package's tests: Debian's chromium and web/'s npm packages.
bash "$here/ensure-web.sh"
