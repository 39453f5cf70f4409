#!/usr/bin/env bash
# Installs the dependencies (if missing), configures and builds vild into build/.
# Usage: tools/build.sh [extra cmake -D options]
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
if [ "$(id -u)" -eq 0 ]; then tools/install-deps.sh; else sudo tools/install-deps.sh; fi
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
if [ -f build/CMakeCache.txt ] && ! grep -q "CMAKE_GENERATOR:INTERNAL=${generator[1]:-Unix Makefiles}" build/CMakeCache.txt; then
  rm -rf build   # generator changed
fi
cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DVILD_WERROR="$werror" "$@"
cmake --build build --parallel "$(nproc)"
