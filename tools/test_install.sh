#!/usr/bin/env bash
# tools/test_install.sh: vild as a library, checked against the *installed* package only.
#   tools/test_install.sh [--build DIR] [--work DIR] STEP...
# STEPs (CTest runs each as a test labelled slow, `install` first; cmake/VildPackageTests.cmake):
#   install    cmake --install DIR --prefix WORK/stage, then moves the tree to WORK/prefix (the
#              package must be relocatable) and checks that no installed CMake file or header
#              names the source or build tree, and that the moved `vild` finds its own copies of
#              the experiment specs (share/vild, relative to the program) and VILD_SHARE_DIR wins
#   examples   configures, builds and runs examples/custom_env, custom_reward and custom_trainer with
#              only -DCMAKE_PREFIX_PATH=WORK/prefix
#   envs_only  tests/package/envs_only: find_package(vild COMPONENTS envs) with LibTorch disabled
#   headers    tests/package/headers: every installed header compiled alone; no `using namespace`
# Defaults: --build build, --work BUILD/package_test.
set -euo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$SRC/build
WORK=""
steps=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD=$(cd "$2" && pwd); shift 2 ;;
    --work) WORK=$2; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) steps+=("$1"); shift ;;
  esac
done
[ ${#steps[@]} -gt 0 ] || steps=(install examples envs_only headers)
WORK=${WORK:-$BUILD/package_test}
PREFIX=$WORK/prefix
fail() { echo "test_install: FAIL: $*" >&2; exit 1; }

# a downstream build: only the installed prefix, no package registry, no vild source tree
downstream() {  # name source_dir [cmake args...]
  local name=$1 src=$2; shift 2
  local bin=$WORK/$name
  rm -rf "$bin"
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  echo "== $name: configure $src against $PREFIX"
  cmake -S "$src" -B "$bin" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$PREFIX" \
    -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF \
    "${launcher[@]}" "$@" >"$bin.configure.log" 2>&1 || { cat "$bin.configure.log"; fail "$name: configure"; }
  local dir
  dir=$(sed -n 's/^vild_DIR:PATH=//p' "$bin/CMakeCache.txt")
  [[ "$dir" == "$PREFIX"/*/cmake/vild ]] || fail "$name: found vild in '$dir', expected it under $PREFIX"
  echo "== $name: build"
  cmake --build "$bin" -j "${JOBS:-2}" >"$bin.build.log" 2>&1 || { tail -50 "$bin.build.log"; fail "$name: build"; }
}

[ -f "$PREFIX/lib/cmake/vild/vildConfig.cmake" ] || [[ " ${steps[*]} " == *" install "* ]] ||
  fail "no installed package in $PREFIX: run the install step first"

for step in "${steps[@]}"; do
  case "$step" in
    install)
      rm -rf "$WORK"
      mkdir -p "$WORK"
      echo "== install: cmake --install $BUILD --prefix $WORK/stage"
      cmake --install "$BUILD" --prefix "$WORK/stage" >"$WORK/install.log" || { cat "$WORK/install.log"; fail "cmake --install"; }
      mv "$WORK/stage" "$PREFIX"  # from here on the package lives where it was not installed to
      for f in lib/cmake/vild/vildConfig.cmake lib/cmake/vild/vildConfigVersion.cmake \
               lib/cmake/vild/vild-targets.cmake lib/cmake/vild/vild-envs-targets.cmake \
               bin/vild bin/vild_deploy include/vild/vild/version_macros.h include/vild/envs/registry.h \
               include/vild/algorithms/rl/sac.h share/vild/tools/experiments/tiny.json \
               share/vild/tools/quickstart.sh share/vild/envs/assets/hopper.xml \
               share/vild/tools/plot/report_plots.py; do
        [ -e "$PREFIX/$f" ] || fail "not installed: $f"
      done
      for lib in envs core nets algorithms; do
        ls "$PREFIX"/lib*/libvild_$lib.* >/dev/null 2>&1 || fail "not installed: lib/libvild_$lib"
      done
      if grep -rlF -e "$SRC" -e "$BUILD" "$PREFIX/lib/cmake" "$PREFIX/include"; then
        fail "the files above name the source or build tree (the package would not be relocatable)"
      fi
      "$PREFIX/bin/vild" --version | grep -qx "vild [0-9]*\.[0-9]*\.[0-9]*" || fail "vild --version"
      "$PREFIX/bin/vild" envs | grep -q "Hopper-v2" || fail "vild envs"
      # the moved program finds the specs under its own share/vild (a name only the install has), and
      # VILD_SHARE_DIR overrides that (a name only the override has)
      cp "$PREFIX/share/vild/tools/experiments/tiny.json" "$PREFIX/share/vild/tools/experiments/only_installed.json"
      (cd "$WORK" && "$PREFIX/bin/vild" experiment run only_installed --out "$WORK/exp" --dry-run >"$WORK/exp.log" 2>&1) ||
        { cat "$WORK/exp.log"; fail "the moved vild did not find share/vild/tools/experiments/only_installed.json"; }
      grep -q "pendulum/sac/seed2" "$WORK/exp.log" || { cat "$WORK/exp.log"; fail "experiment dry run: no run listed"; }
      rm "$PREFIX/share/vild/tools/experiments/only_installed.json"
      mkdir -p "$WORK/override/tools/experiments"
      cp "$PREFIX/share/vild/tools/experiments/tiny.json" "$WORK/override/tools/experiments/only_in_override.json"
      (cd "$WORK" && VILD_SHARE_DIR="$WORK/override" "$PREFIX/bin/vild" experiment run only_in_override \
        --out "$WORK/exp2" --dry-run >"$WORK/exp2.log" 2>&1) ||
        { cat "$WORK/exp2.log"; fail "VILD_SHARE_DIR=$WORK/override: spec only_in_override not found"; }
      echo "install: OK ($PREFIX)"
      ;;
    examples)
      for ex in custom_env custom_reward custom_trainer; do
        downstream "$ex" "$SRC/examples/$ex"
        echo "== $ex: run"
        (cd "$WORK/$ex" && "./$ex" "$WORK/$ex/run") || fail "$ex exited with $?"
      done
      echo "examples: OK"
      ;;
    envs_only)
      downstream envs_only "$SRC/tests/package/envs_only" -DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON
      grep -q "^Torch_DIR:PATH=.*cmake/Torch" "$WORK/envs_only/CMakeCache.txt" && fail "envs_only found Torch"
      if command -v readelf >/dev/null && readelf -d "$WORK/envs_only/envs_only" | grep -q "libtorch\|libc10"; then
        fail "envs_only links torch"
      fi
      "$WORK/envs_only/envs_only" || fail "envs_only exited with $?"
      echo "envs_only: OK"
      ;;
    headers)
      downstream headers "$SRC/tests/package/headers"
      echo "headers: OK ($(grep -o '[0-9]* headers' "$WORK/headers.configure.log" | head -1))"
      ;;
    *) fail "unknown step '$step' (install, examples, envs_only, headers)" ;;
  esac
done
