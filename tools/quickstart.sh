#!/usr/bin/env bash
# The main job on its embedded default: installs and builds if needed, then runs short
# demonstration rollouts on Pendulum-v0 and HalfCheetah-v2 and prints returns and steps/s.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/vild ] || tools/build.sh
./build/vild envs
echo
./build/vild rollout --env Pendulum-v0 --policy random --episodes 100 --seed 0
./build/vild rollout --env Pendulum-v0 --policy random --episodes 100 --seed 0 --num-envs 8 --threads 2
./build/vild rollout --env HalfCheetah-v2 --policy random --episodes 16 --seed 0 --num-envs 16 --threads 1
./build/vild rollout --env HalfCheetah-v2 --policy random --episodes 16 --seed 0 --num-envs 16 --threads 2
