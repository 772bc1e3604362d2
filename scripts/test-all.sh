#!/usr/bin/env bash
# The whole test suite, Rust and Python, from a clean checkout.
#
#   bash scripts/test-all.sh
#
# Rust: the core crate's unit and doc tests, the workspace-level integration and property
# tests (tests/), and a smoke run of the benchmarks. Python: builds the wheel into a fresh
# virtual environment (JOINTLOAD_VENV, default .venv-test) with the `test` extra (pytest,
# Pinocchio, mypy), then runs python/tests, which include the peer cross-check and stubtest.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests"
cargo test --all-targets
cargo test --doc -p jointload

echo "== Python tests"
venv="${JOINTLOAD_VENV:-.venv-test}"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet '.[test]'
"$venv/bin/python" -m pytest python/tests -q
