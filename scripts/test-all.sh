#!/usr/bin/env bash
# The single test command: the Rust tests of the workspace, then the Python package built as a
# wheel, installed in a virtual environment and tested with pytest.
#
#   bash scripts/test-all.sh
#
# Needs a stable Rust toolchain, Python >= 3.9 with venv, and Chromium for the browser tests of the
# HTML pages: scripts/setup.sh checks both before anything is built, installs what is missing with
# apt-get when run as root, and otherwise stops at once with one line saying what to install. The
# virtual environment is .venv at the repository root (override with DFSTAB_VENV); the packages come
# from the package index: maturin, numpy, pytest, control, matplotlib, mypy. The workspace is built
# once (the tests' build also makes target/release/dfstab, which the Python tests compare with).
# Exit status: non-zero if any step fails, including a pytest run that collects no test (pytest's
# exit status 5).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PY="${PYTHON:-python3}"
VENV="${DFSTAB_VENV:-$ROOT/.venv}"

START=$SECONDS
step() { printf '\n==> [%dm%02ds] %s\n' $(((SECONDS - START) / 60)) $(((SECONDS - START) % 60)) "$*"; }
FAILED=()
# A failing check is recorded and the later ones still run (so one run shows every failure); the
# script exits non-zero at the end if any failed. Setup steps (venv, wheel) stop at once.
check() {
    local name="$1"
    shift
    step "$name"
    if ! "$@"; then
        FAILED+=("$name")
        echo "FAILED: $name" >&2
    fi
}

step "what the tests need besides Rust (scripts/setup.sh: Python venv, Chromium)"
PYTHON="$PY" bash scripts/setup.sh
check "scripts/tests/setup-test.sh (setup.sh on a PATH without Chromium)" bash scripts/tests/setup-test.sh

check "cargo fmt --all -- --check" cargo fmt --all -- --check
check "cargo clippy -p dfstab-py --all-targets -- -D warnings" cargo clippy -p dfstab-py --all-targets -- -D warnings
check "cargo test --workspace --release" cargo test --workspace --release --no-fail-fast

step "Python virtual environment: $VENV"
if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
VPY="$VENV/bin/python"
"$VPY" -m pip install --quiet --upgrade pip
"$VPY" -m pip install --quiet maturin numpy pytest control matplotlib mypy

step "build and install the wheel (maturin build --release)"
WHEELS="$ROOT/target/wheels"
rm -f "$WHEELS"/dfstab-*.whl
# The wheel's build reuses the library the tests' build compiled (crates/dfstab-py/Cargo.toml asks
# for the workspace's features); if a dependency change breaks that, say so (it costs minutes).
MATURIN_LOG="$(mktemp)"
"$VENV/bin/maturin" build --release --manifest-path crates/dfstab-py/Cargo.toml --out "$WHEELS" --interpreter "$VPY" 2>&1 | tee "$MATURIN_LOG"
if grep -qE 'Compiling dfstab(-report)? v' "$MATURIN_LOG"; then
    echo "note: the wheel's build compiled dfstab again: its features differ from the workspace's (see the feature list in crates/dfstab-py/Cargo.toml)" >&2
fi
rm -f "$MATURIN_LOG"
"$VPY" -m pip install --quiet --force-reinstall --no-deps "$WHEELS"/dfstab-*.whl

step "pytest crates/dfstab-py/tests"
# Run from outside the source tree so that the installed wheel, not the sources, is imported.
set +e
(cd "$ROOT/crates/dfstab-py/tests" && DFSTAB_BIN="$ROOT/target/release/dfstab" MPLBACKEND=Agg \
    "$VPY" -m pytest -q -p no:cacheprovider --rootdir "$ROOT/crates/dfstab-py/tests" .)
status=$?
set -e
if [ "$status" -eq 5 ]; then
    echo "error: pytest collected no tests" >&2
    FAILED+=("pytest (no tests collected)")
elif [ "$status" -ne 0 ]; then
    FAILED+=("pytest (exit status $status)")
fi
echo
if [ "${#FAILED[@]}" -ne 0 ]; then
    printf 'FAILED: %s\n' "${FAILED[@]}" >&2
    exit 1
fi
echo "all tests passed in $(((SECONDS - START) / 60)) min $(((SECONDS - START) % 60)) s"
