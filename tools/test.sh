#!/usr/bin/env bash
# Installs the dependencies (if missing), builds, and runs the whole test suite with CTest.
# This is the README's test command and what CI runs.
#   tools/test.sh             every test (labels `unit` and `slow`)
#   tools/test.sh --fast      only the tests labelled `unit` (no learning runs, no processes
#                             killed and resumed; the `slow` label is left out)
#   tools/test.sh --sanitize  an ASan + UBSan build in build-asan/ and the reliability catalogue
#                             there (extra arguments go to ctest)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  # build/ is untouched; tests/reliability/README.md lists the catalogue (the HDF5 fuzz pass included)
  shift
  export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVILD_SANITIZE=address,undefined
  cmake --build build-asan --parallel "$(nproc)" --target vild reliability_tests reliability_slow_tests reliability_fuzz_tests
  # libtorch is not instrumented and keeps global allocations alive: no leak check
  export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  exec ctest --test-dir build-asan -R '^(RunLock|AtomicFile|CheckpointFile|StopSignal|StrictValues|ExportInputs|H5Fuzz|RunProcess)' \
    --output-on-failure --timeout 3000 "$@"
fi
labels=()
for arg in "$@"; do
  case "$arg" in
    --fast) labels=(-L '^unit$') ;;
    *) echo "usage: tools/test.sh [--fast | --sanitize [ctest args]] (got '$arg')" >&2; exit 2 ;;
  esac
done
tools/build.sh
# the include rules of docs/architecture.md (layers, torch-free envs/, no <torch/torch.h> in headers)
tools/check_layers.sh
cd build
ctest --output-on-failure --parallel "$(nproc)" --timeout 1500 "${labels[@]}"
