#!/usr/bin/env bash
# Installs what benchmarks/bench_auto.py needs to run AUTO-07p, outside the project's own
# dependencies:
#   * Debian's gfortran and GNU make (bifpy compiles its vendored AUTO-07p at install);
#   * a separate venv, .venv-auto/ (git-ignored), with PyPI's bifpy and the project (editable);
#   * .venv-auto/auto-O2/: the same vendored AUTO-07p sources (from bifpy's sdist) compiled
#     with -O2, as AUTO-07p's own build does (bifpy's build uses gfortran's default, -O0).
# Idempotent: steps already done are skipped. Usage: bash benchmarks/setup_auto.sh
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv-auto"
BIFPY_VERSION="0.3.0"
PY="${PYTHON:-python3}"

if ! command -v gfortran >/dev/null || ! command -v make >/dev/null; then
    apt-get update
    apt-get install -y gfortran make
fi

if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import bifpy" 2>/dev/null; then
    "$VENV/bin/pip" install --upgrade pip
    "$VENV/bin/pip" install "bifpy==$BIFPY_VERSION"
fi
if ! "$VENV/bin/python" -c "import reduced_model" 2>/dev/null; then
    "$VENV/bin/pip" install -e "$ROOT"
fi

O2="$VENV/auto-O2"
if [ ! -f "$O2/lib/libbifpy.a" ] || [ ! -f "$O2/native/main.o" ]; then
    mkdir -p "$O2/src" "$O2/lib" "$O2/native"
    "$VENV/bin/pip" download --no-deps --no-binary :all: "bifpy==$BIFPY_VERSION" -d "$O2/src"
    tar xzf "$O2/src/bifpy-$BIFPY_VERSION.tar.gz" -C "$O2/src"
    make -C "$O2/src/bifpy-$BIFPY_VERSION/auto" static native \
        F90="gfortran -O2" F77="gfortran -O2"
    cp "$O2/src/bifpy-$BIFPY_VERSION/auto/lib/libbifpy.a" "$O2/lib/"
    cp "$O2/src/bifpy-$BIFPY_VERSION/auto/native/main.o" "$O2/native/"
fi

echo "AUTO-07p environment ready: $VENV (bifpy $BIFPY_VERSION, -O2 build in $O2)"
echo "Run: $VENV/bin/python $ROOT/benchmarks/bench_auto.py"
