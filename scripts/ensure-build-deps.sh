#!/usr/bin/env bash
# Installs what the build links against and is missing: libjpeg-turbo's
# TurboJPEG library and pkg-config, which finds it (the `turbojpeg` feature,
# on by default: JPEG decode with shrink-on-load, and encode).
set -euo pipefail
if command -v pkg-config >/dev/null && pkg-config --exists libturbojpeg; then
  exit 0
fi
echo "installing libturbojpeg0-dev and pkg-config (JPEG through libjpeg-turbo)" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libturbojpeg0-dev pkg-config >/dev/null
pkg-config --exists libturbojpeg || { echo "error: libturbojpeg0-dev installed but pkg-config cannot find libturbojpeg" >&2; exit 1; }
