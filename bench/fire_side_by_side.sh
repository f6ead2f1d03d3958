#!/usr/bin/env bash
# The fire solver's accuracy case and pyretechnics' same-size case, one after the other on
# the same core, in one go (docs/performance.md): `bash bench/fire_side_by_side.sh`.
# pyretechnics goes into target/pyre (pinned) unless PYRE_PYTHON names a Python that has it.
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PYRE_PYTHON:-target/pyre/bin/python}
if [ ! -x "$py" ]; then
    python3 -m venv target/pyre
    target/pyre/bin/pip install -q pyretechnics==2026.10.20
    py=target/pyre/bin/python
fi
cargo build --release -q -p fireswarm-fire --example fire_case
core=$(( $(nproc) - 1 ))
echo "fireswarm-fire, 400 x 400, 900 s (three runs, core $core):"
for _ in 1 2 3; do taskset -c "$core" target/release/examples/fire_case 400; done
echo "pyretechnics, 400 x 400, 900 s (core $core):"
taskset -c "$core" "$py" bench/pyretechnics_case.py
