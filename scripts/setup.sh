#!/usr/bin/env bash
# What the test command needs beyond a stable Rust toolchain, checked before anything is built:
#
#   - Python >= 3.9 with `venv` and `ensurepip` (the Python package is tested in a virtual
#     environment; Debian/Ubuntu ship them as python3-venv);
#   - a Chromium for the browser tests of the HTML pages (Debian's `chromium`), found as `chromium`
#     or `chromium-browser` on PATH, or named by DFSTAB_CHROMIUM.
#
# What is missing is installed with apt-get when this runs as root on a machine that has apt-get;
# otherwise the script stops at once with one line saying what to install, and exits 1.
#
#   bash scripts/setup.sh          # exit 0: everything is there (or was installed)
#
# PYTHON names the interpreter (default python3). scripts/tests/setup-test.sh tests this script on a
# PATH without Chromium, as root and not.
set -euo pipefail

PY="${PYTHON:-python3}"

# Prints the Chromium executable, if any.
find_chromium() {
    if [ -n "${DFSTAB_CHROMIUM:-}" ] && [ -x "$DFSTAB_CHROMIUM" ]; then
        printf '%s\n' "$DFSTAB_CHROMIUM"
        return 0
    fi
    command -v chromium 2>/dev/null || command -v chromium-browser 2>/dev/null || return 1
}

have_python_venv() {
    "$PY" -c 'import sys, venv, ensurepip; sys.exit(0 if sys.version_info >= (3, 9) else 1)' >/dev/null 2>&1
}

missing=()
have_python_venv || missing+=(python3-venv python3-pip)
find_chromium >/dev/null || missing+=(chromium)

if [ "${#missing[@]}" -eq 0 ]; then
    exit 0
fi

if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing ${missing[*]} (apt-get)" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
    hash -r
    if ! have_python_venv; then
        echo "error: '$PY -m venv' is still not available after installing ${missing[*]}" >&2
        exit 1
    fi
    if ! find_chromium >/dev/null; then
        echo "error: chromium is still not on PATH after installing it (set DFSTAB_CHROMIUM to the browser)" >&2
        exit 1
    fi
    exit 0
fi

echo "error: the tests need ${missing[*]}: install them (as root: apt-get install -y ${missing[*]}), or set DFSTAB_CHROMIUM to a Chromium executable" >&2
exit 1
