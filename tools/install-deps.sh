#!/usr/bin/env bash
# Installs every Debian bookworm package vild needs to build, test and run.
# Idempotent: packages already present are skipped. Needs root (or sudo); never prompts.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libtorch-dev              # LibTorch 1.13.1, CPU
  libopenblas-openmp-dev    # libtorch calls the system BLAS; the reference BLAS is ~6x slower
  libmujoco-dev libqhull-dev
  libbox2d-dev
  libeigen3-dev libfmt-dev libgtest-dev libhdf5-dev libcli11-dev
  nlohmann-json3-dev        # JSON: --json output, summary.json, specs, state files
  zlib1g-dev                # CRC-32 of checkpoint files (vild/checkpoint_file.cc)
  python3-torch             # checks that exported TorchScript loads in Python
  python3-matplotlib        # experiment reports (figures)
  slurm-wlm munge           # `vild experiment run --backend slurm` and its one-node cluster test
  openmpi-bin libopenmpi-dev  # `mpirun ... vild experiment run --backend mpi` and its test
  libgloo-dev               # build/vild_bench_allreduce (docs/scaling.md: data-parallel costs)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"

# make OpenBLAS (openmp flavour) the system BLAS/LAPACK if alternatives point elsewhere
for alt in libblas.so.3-x86_64-linux-gnu liblapack.so.3-x86_64-linux-gnu; do
  target=$(update-alternatives --list "$alt" 2>/dev/null | grep openblas-openmp | head -n1 || true)
  if [ -n "$target" ]; then $SUDO update-alternatives --set "$alt" "$target" >/dev/null; fi
done
echo "install-deps: done"
