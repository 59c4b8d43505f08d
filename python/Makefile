# Python package of hammer-gym. Run from this directory; the venv is the active one.
# Set CARGO_TARGET_DIR to share a build directory.
.PHONY: dev release install test lint format all

dev:  ## editable install, dev profile (fast to build; dependencies still optimized)
	maturin develop -m Cargo.toml --profile dev

release:  ## editable install, release profile
	maturin develop --release -m Cargo.toml

install:  ## what a user does: build the wheel with maturin from PyPI and install it
	pip install ".[test]"

test:
	cargo test -p hammer-py
	python -m pytest tests

lint:
	ruff check .
	ruff format --check .
	cargo fmt -p hammer-py --check
	cargo clippy -p hammer-py --no-deps --all-targets -- -D warnings

format:
	ruff format .
	ruff check --fix .
	cargo fmt -p hammer-py

all: lint dev test
