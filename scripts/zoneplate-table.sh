#!/usr/bin/env bash
# RMSE against run time for each pattern and spp (the zone plate's first
# error-versus-time table). Usage: scripts/zoneplate-table.sh [SIZE] [FILTER]
set -euo pipefail
size=${1:-512x512}
filter=${2:-box}
# shellcheck source=nyquist-bin.sh
source "$(dirname "$0")/nyquist-bin.sh"
out=$(mktemp -d)
printf '| pattern | spp | RMSE | inside Nyquist | outside | render ms (incl. readback, excl. pipeline build) |\n|---|---|---|---|---|---|\n'
for pattern in grid jitter sobol; do
  for spp in 1 4 16 64; do
    log=$("$bin" zoneplate -o "$out/zp.png" --size "$size" --filter "$filter" --pattern "$pattern" --spp "$spp" 2>&1)
    ms=$(grep 'samples placed' <<<"$log" | grep -o 'in [0-9.]* ms' | tr -dc '0-9.')
    read -r all inside outside < <(sed -n 's/.*RMSE vs exact: \([^ ]*\) (inside the Nyquist radius \([^,]*\), outside \([^)]*\)).*/\1 \2 \3/p' <<<"$log")
    printf '| %s | %s | %s | %s | %s | %s |\n' "$pattern" "$spp" "$all" "$inside" "$outside" "$ms"
  done
done
log=$("$bin" zoneplate -o "$out/zp.png" --size "$size" --filter "$filter" --adaptive 2>&1)
ms=$(grep 'samples placed' <<<"$log" | grep -o 'in [0-9.]* ms' | tr -dc '0-9.')
read -r all inside outside < <(sed -n 's/.*RMSE vs exact: \([^ ]*\) (inside the Nyquist radius \([^,]*\), outside \([^)]*\)).*/\1 \2 \3/p' <<<"$log")
printf '| jitter adaptive (target 0.01) | %s | %s | %s | %s | %s |\n' "$(grep -o 'adaptive used [0-9]*' <<<"$log" | tr -dc '0-9') samples" "$all" "$inside" "$outside" "$ms"
rm -rf "$out"
