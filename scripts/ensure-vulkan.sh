#!/usr/bin/env bash
# Installs lavapipe (mesa-vulkan-drivers) when no Vulkan ICD is present.
set -euo pipefail
have_icd() {
  compgen -G "/usr/share/vulkan/icd.d/*.json" >/dev/null || compgen -G "/etc/vulkan/icd.d/*.json" >/dev/null
}
if have_icd; then
  exit 0
fi
echo "no Vulkan driver found: installing lavapipe (mesa-vulkan-drivers)" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers >/dev/null
have_icd || { echo "error: mesa-vulkan-drivers installed but no Vulkan ICD appeared" >&2; exit 1; }
