#!/usr/bin/env bash
# Tests scripts/setup.sh on a PATH without Chromium: a non-root user gets one line naming the
# package and exit 1 at once, nothing installed; root gets `apt-get install ... chromium`, after
# which the (stub) browser is found and the script exits 0; with a browser on PATH nothing is
# installed. `id` and `apt-get` are stubs, so the test needs no root and changes nothing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

# The interpreter itself (not a pyenv shim, which needs its own PATH).
PY_REAL="$("${PYTHON:-python3}" -c 'import sys; print(sys.executable)')"
fail() { echo "setup-test: FAIL: $*" >&2; exit 1; }

# A PATH of its own: only the tools setup.sh uses, linked from this machine, plus the stubs.
mkdir -p "$T/bin" "$T/installed"
for tool in bash env cat printf mkdir; do
    p="$(command -v "$tool" 2>/dev/null)" || continue
    ln -s "$p" "$T/bin/$tool"
done
cat >"$T/bin/id" <<STUB
#!$(command -v bash)
echo "\${FAKE_UID:-1000}"
STUB
cat >"$T/bin/apt-get" <<STUB
#!$(command -v bash)
echo "apt-get \$*" >>"$T/apt.log"
case " \$* " in
  *" install "*chromium*)
    printf '#!%s\necho fake chromium\n' "$(command -v bash)" >"$T/installed/chromium"
    /bin/chmod +x "$T/installed/chromium" ;;
esac
STUB
/bin/chmod +x "$T/bin/id" "$T/bin/apt-get"

run() { # run KIND: setup.sh on the stripped PATH; stdout+stderr in $T/out, status in $status
    set +e
    env -i PATH="$T/bin:$T/installed" PYTHON="$PY_REAL" HOME="$T" "$@" \
        "$T/bin/bash" "$ROOT/scripts/setup.sh" >"$T/out" 2>&1
    status=$?
    set -e
}

# 1. Not root, no Chromium: one line naming chromium, exit 1, apt-get never called.
rm -f "$T/apt.log" "$T/installed/chromium"
run FAKE_UID=1000
[ "$status" = 1 ] || fail "non-root without chromium: exit $status, want 1 ($(cat "$T/out"))"
[ "$(wc -l <"$T/out")" = 1 ] || fail "non-root: want one line, got: $(cat "$T/out")"
grep -q "apt-get install -y chromium" "$T/out" || fail "non-root: the line does not say what to install: $(cat "$T/out")"
[ ! -e "$T/apt.log" ] || fail "non-root: apt-get was called"

# 2. Root, no Chromium: apt-get installs it, then it is found: exit 0.
rm -f "$T/apt.log" "$T/installed/chromium"
run FAKE_UID=0
[ "$status" = 0 ] || fail "root without chromium: exit $status, want 0 ($(cat "$T/out"))"
grep -q "install -y -qq chromium" "$T/apt.log" || fail "root: apt-get did not install chromium: $(cat "$T/apt.log" 2>/dev/null)"

# 3. Chromium present: nothing installed, exit 0, silent.
rm -f "$T/apt.log"
run FAKE_UID=1000
[ "$status" = 0 ] || fail "with chromium: exit $status ($(cat "$T/out"))"
[ ! -e "$T/apt.log" ] || fail "with chromium: apt-get was called"
[ ! -s "$T/out" ] || fail "with chromium: unexpected output: $(cat "$T/out")"

# 4. DFSTAB_CHROMIUM names a browser outside PATH.
rm -f "$T/apt.log"; mv "$T/installed/chromium" "$T/browser"
run FAKE_UID=1000 DFSTAB_CHROMIUM="$T/browser"
[ "$status" = 0 ] || fail "DFSTAB_CHROMIUM: exit $status ($(cat "$T/out"))"

echo "setup-test: PASS: refuses in one line without root, installs as root, accepts a browser on PATH or in DFSTAB_CHROMIUM"
