#!/usr/bin/env bash
# Every test of the project (README.md "Quick start"; CI runs this after fmt and clippy):
# 1. the Rust workspace's tests, and the module and crate graphs' rules;
# 2. the Python package built from this checkout into the virtual environment target/py
#    (pinned versions, python/requirements.txt) and its tests, the federated run on Flower
#    among them (a SuperLink, SuperNodes and the world as processes on loopback);
# 3. the Ray sweep test on a real local cluster, in a network namespace with loopback only
#    (Ray would otherwise announce the host's own address);
# 4. the third-party learner examples for a few thousand steps (the plumbing, not a result).
set -euo pipefail
cd "$(dirname "$0")/.."
step() { echo "test.sh: $1 done at ${SECONDS} s"; }

# In release: the Python extension below is built in release too, so the two builds share
# every dependency compiled once (a debug test build was a second whole build, 8 minutes of
# CI's 2 cores), and the fire and learning tests run at full speed.
cargo test --workspace --release
step "Rust tests"
# The architecture's two rules that no compiler checks: no module of a crate imports one that
# imports it back, and the world server links no plotting library.
python3 scripts/check_modules.py
if cargo tree -p fireswarm-world -e normal --prefix none | grep -E '^(plotters|gif|fireswarm-viz) '; then
  echo "scripts/test.sh: fireswarm-world links a plotting library (above)" >&2
  exit 1
fi

venv=target/py
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
# No wheel cache: torch and its CUDA wheels would take ~3 GB more disk a second time.
pip() { "$venv/bin/pip" --disable-pip-version-check --no-cache-dir "$@"; }
# Exact versions of everything (python/requirements.lock, resolved from requirements.txt),
# installed unless the environment already holds exactly them. pip keeps every wheel of one
# call on disk until the call ends, so the largest ones go one call each.
lock=python/requirements.lock
pins() { grep -v '^#' "$lock" | sort -f; }
installed() { pip freeze --all | grep -v -i '^fireswarm\|^triton\|^pip==' | sort -f; }
if [ "$(pins)" != "$(installed)" ]; then
  heavy='^(torch|ray)==|^(nvidia|cuda)-'
  for req in $(pins | grep -E "$heavy"); do pip install --quiet --no-deps "$req"; done
  pins | grep -v -E "$heavy" | pip install --quiet --no-deps -r /dev/stdin
fi
# maturin is found on PATH by the build; the build reuses target/ like cargo does.
step "Python environment"
PATH="$PWD/$venv/bin:$PATH" pip install --quiet --no-build-isolation .
py="$PWD/$venv/bin/python"
step "Python extension"

# Two workers (pytest-xdist): the Flower tests spend most of their time waiting on processes.
"$py" -m pytest -q -n 2 --durations=12 python/tests --ignore=python/tests/test_ray.py
step "Python tests"

if unshare --net true 2>/dev/null; then
  unshare --net sh -c "ip link set lo up && FIRESWARM_REQUIRE_RAY=1 '$py' -m pytest -q python/tests/test_ray.py"
else
  echo "scripts/test.sh: cannot make a network namespace here (unshare --net needs root); the Ray test is skipped" >&2
  "$py" -m pytest -q python/tests/test_ray.py
fi

step "Ray test"
"$py" -W ignore examples/sb3_supersuit.py --timesteps 3000
"$py" -W ignore examples/torchrl_mappo.py --frames 4000
step "examples"
