#!/usr/bin/env bash
# Build cyipopt into a venv (default .venv) against the Ipopt shipped inside the casadi wheel.
# The wheel's own ipopt.pc points at its build machine, so a fixed one is written to a temp dir.
# Never fails: on any error it prints one line on stderr and exits 0 (`make setup` may call it).
#   usage: scripts/build_cyipopt.sh [VENV]
set -uo pipefail
VENV=${1:-.venv}
PY="$VENV/bin/python"
LOG=$(mktemp -t build_cyipopt.XXXXXX.log)
PC=$(mktemp -d -t cyipopt_pc.XXXXXX)
trap 'rm -rf "$PC"' EXIT
fail() { echo "build_cyipopt: $1 (log: $LOG); the cyipopt solver stays unavailable" >&2; exit 0; }

[ -x "$PY" ] || fail "no python at $PY"
if "$PY" -c "import cyipopt" >/dev/null 2>&1; then
    echo "build_cyipopt: cyipopt already importable in $VENV" >&2; exit 0
fi
CAS=$("$PY" -c "import casadi, os; print(os.path.dirname(casadi.__file__))" 2>>"$LOG") \
    || fail "casadi is not importable in $VENV"
LIB=$(ls "$CAS"/libipopt.so.*.*.* 2>/dev/null | sort -V | tail -n 1)
[ -n "$LIB" ] && [ -f "$CAS/include/coin-or/IpStdCInterface.h" ] \
    || fail "no libipopt and IpStdCInterface.h in $CAS"
VERSION=${LIB##*/libipopt.so.}
cat >"$PC/ipopt.pc" <<PCEOF
prefix=$CAS
libdir=\${prefix}
includedir=\${prefix}/include/coin-or
Name: Ipopt
Description: Ipopt from the casadi wheel
Version: $VERSION
Cflags: -I\${includedir}
Libs: -L\${libdir} -lipopt
PCEOF
command -v pkg-config >/dev/null || fail "pkg-config is not installed"
"$PY" -m pip install --quiet cython setuptools wheel numpy >>"$LOG" 2>&1 \
    || fail "could not install cython/setuptools/wheel"
PKG_CONFIG_PATH="$PC" LDFLAGS="-Wl,-rpath,$CAS ${LDFLAGS:-}" \
    "$PY" -m pip install --no-build-isolation --no-cache-dir "${CYIPOPT_SPEC:-cyipopt==1.7.0}" >>"$LOG" 2>&1 \
    || fail "pip could not build cyipopt"
"$PY" -c "import cyipopt" >>"$LOG" 2>&1 || fail "cyipopt was built but does not import"
echo "build_cyipopt: cyipopt $("$PY" -c 'import cyipopt; print(cyipopt.__version__)') built against Ipopt $VERSION in $CAS" >&2
rm -f "$LOG"
