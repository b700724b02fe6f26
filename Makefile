# nyquist: `make demo` and `make test` do everything on a fresh Debian/Ubuntu
# machine (they install what is missing; run as root or with sudo).

SHELL := /bin/bash
CARGO ?= cargo
# wgpu/Mesa warn when this is unset; any private directory will do.
export XDG_RUNTIME_DIR ?= /tmp/nyquist-xdg-$(shell id -u)

.PHONY: demo test build build-deps vulkan deps fmt clippy unit python wheel pytest shaders web web-test web-bench web-golden clean-out

demo: vulkan build
	@bash scripts/demo.sh

build: build-deps
	@mkdir -p -m 700 $(XDG_RUNTIME_DIR)
	$(CARGO) build

# libjpeg-turbo (TurboJPEG) and pkg-config, which the default build links.
build-deps:
	@bash scripts/ensure-build-deps.sh

# lavapipe (Mesa's CPU Vulkan driver) when no Vulkan driver is installed.
vulkan:
	@bash scripts/ensure-vulkan.sh

# Everything the tests need: a Vulkan driver, ImageMagick and Pillow (the
# peers the convention tests compare against), the SPIR-V and GLSL
# validators, Xvfb, and Dawn (the `webgpu` npm package) for the WebGPU check.
deps: build-deps
	@bash scripts/install-test-deps.sh

fmt:
	$(CARGO) fmt --check

clippy:
	$(CARGO) clippy --workspace --all-targets -- -D warnings

unit:
	@mkdir -p -m 700 $(XDG_RUNTIME_DIR)
	$(CARGO) test

test: deps fmt clippy unit pytest web-test

# The Python package (python/): a venv under target/ filled from PyPI
# (maturin, numpy, pytest, Pillow, Ray Data), and the extension module built
# into it by `maturin develop` (the same dev profile and target dir as cargo).
PYTHON ?= python3
TARGET_DIR := $(or $(CARGO_TARGET_DIR),target)
VENV ?= $(TARGET_DIR)/python-venv
PY_DEPS := "maturin>=1.16,<2" "numpy>=1.21" pytest pillow "ray[data]>=2.60,<2.62"

$(VENV)/.ready: Makefile
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check $(PY_DEPS)
	touch $@

python: build-deps $(VENV)/.ready
	cd python && VIRTUAL_ENV=$(abspath $(VENV)) $(abspath $(VENV))/bin/maturin develop --quiet

# An abi3 wheel for Python >= 3.9 in target/wheels, optimised, with the
# shared libraries it links (libturbojpeg) copied in by maturin's repair:
# pip install target/wheels/nyquist-*.whl
wheel: build-deps $(VENV)/.ready
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check patchelf
	cd python && PATH=$(abspath $(VENV))/bin:$$PATH $(abspath $(VENV))/bin/maturin build --release --quiet --out $(abspath $(TARGET_DIR))/wheels

# The pytest suite, against the CLI binary `cargo test` built (built here
# only when missing: `cargo build` after `cargo test` would recompile the
# dependencies whose features the dev-dependencies change).
pytest: python
	@mkdir -p -m 700 $(XDG_RUNTIME_DIR)
	test -x $(TARGET_DIR)/debug/nyquist || $(CARGO) build --bin nyquist
	NYQUIST_BIN=$(abspath $(TARGET_DIR)/debug/nyquist) $(VENV)/bin/python -m pytest python/tests -q

# Regenerates shaders/*.wgsl from shaders/src/, and src/shaders/generated.rs
# (the shader table, uniforms and typed overrides) from them
# (tests/library/shader_sources.rs is the generator; `make test` fails while a
# generated file is stale).
shaders:
	NYQUIST_WRITE_SHADERS=1 $(CARGO) test --test library shader_sources::

# The browser package (web/): npm dependencies, then web/dist bundled by
# esbuild with the exported shaders inlined.
web:
	@bash scripts/ensure-web.sh
	cd web && node build.mjs

# Its tests: the planner against the Rust tables (node), and the package and
# page in headless Chromium against the CLI built by `cargo test`.
web-test: web
	@mkdir -p -m 700 $(XDG_RUNTIME_DIR)
	test -x $(TARGET_DIR)/debug/nyquist || $(CARGO) build --bin nyquist
	cd web && NYQUIST_BIN=$(abspath $(TARGET_DIR)/debug/nyquist) node --test test/*.test.mjs

# nyquist-webgpu against pica in the same headless Chromium (README table).
web-bench: web
	cd web && node bench/run.mjs

# Rewrites web/test/golden/tables.json from the Rust tables
# (tests/library/web_golden.rs; `make test` fails while it is stale).
web-golden:
	NYQUIST_WRITE_WEB_GOLDEN=1 $(CARGO) test --test library web_golden

clean-out:
	rm -rf out
