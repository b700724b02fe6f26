# Sourced by the other scripts: sets `bin` to the nyquist binary that
# `make build` (`cargo build`) wrote.
#
# The target directory is wherever cargo puts it: `CARGO_TARGET_DIR`, a
# `build.target-dir` in a cargo config file, or `target/` in the
# repository. `cargo metadata` knows all three; without cargo (or if it
# fails) CARGO_TARGET_DIR is honoured, defaulting to `target`. `NYQUIST`
# overrides the whole search: NYQUIST=/path/to/nyquist scripts/...
# `NYQUIST_PROFILE` picks the profile directory (default `debug`).

nyquist_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

nyquist_target_dir() {
  local json dir=""
  if json=$("${CARGO:-cargo}" metadata --format-version 1 --no-deps \
      --manifest-path "$nyquist_root/Cargo.toml" 2>/dev/null); then
    # One line of JSON; a path holding a quote or a backslash would be
    # escaped there, so such a value is not trusted.
    dir=$(sed -n 's/.*"target_directory":"\([^"\\]*\)".*/\1/p' <<<"$json")
  fi
  if [ -z "$dir" ]; then
    dir=${CARGO_TARGET_DIR:-target}
    # A relative CARGO_TARGET_DIR is relative to where cargo ran; `make`
    # runs it in the repository root.
    case $dir in /*) ;; *) dir="$nyquist_root/$dir" ;; esac
  fi
  printf '%s\n' "$dir"
}

if [ -n "${NYQUIST:-}" ]; then
  bin=$NYQUIST
else
  bin="$(nyquist_target_dir)/${NYQUIST_PROFILE:-debug}/nyquist"
fi
if [ ! -x "$bin" ]; then
  echo "error: no nyquist binary at $bin; run \`make build\` (or set NYQUIST=/path/to/nyquist)" >&2
  exit 1
fi
