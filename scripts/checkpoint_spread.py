"""How far apart the UAVs' copies of each network tensor are in a run's checkpoint.

For every tensor (agent axis first), the mean distance between two agents' copies divided by
the mean norm of a copy: 0 when every UAV holds the same values, about 1.41 (the square root
of 2) for independent draws. docs/results.md, "Federation ablations", reads it for the federated heads
(`v_d`, `k_v`), the others, and the hidden layers. Standard library only.

    python3 scripts/checkpoint_spread.py RUN_OR_COMPARISON [...]
"""
import glob
import json
import math
import os
import struct
import sys
from array import array

TENSORS = [
    "actor.head.v_d.weight",
    "actor.head.k_v.weight",
    "actor.head.heading.weight",
    "actor.head.k_phi.weight",
    "actor.l2.weight",
    "critic.l2.weight",
]


def load(path):
    """The f32 tensors of a safetensors file: name -> (shape, values)."""
    data = open(path, "rb").read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    tensors = {}
    for name, meta in header.items():
        if name == "__metadata__" or meta["dtype"] != "F32":
            continue
        start, end = meta["data_offsets"]
        values = array("f")
        values.frombytes(data[8 + n + start : 8 + n + end])
        tensors[name] = (meta["shape"], values)
    return tensors


def spread(shape, values):
    agents = shape[0]
    per = len(values) // agents
    copies = [values[i * per : (i + 1) * per] for i in range(agents)]
    norm = sum(math.sqrt(sum(x * x for x in c)) for c in copies) / agents
    pairs = [
        math.sqrt(sum((p - q) ** 2 for p, q in zip(copies[i], copies[j])))
        for i in range(agents)
        for j in range(i + 1, agents)
    ]
    return sum(pairs) / len(pairs) / norm


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        runs = sorted(glob.glob(os.path.join(arg, "runs", "*"))) or [arg]
        for run in runs:
            path = os.path.join(run, "checkpoints", "selected.safetensors")
            if not os.path.exists(path):
                path = os.path.join(run, "checkpoints", "latest.safetensors")
            if not os.path.exists(path):
                print(f"{run}: no checkpoint", file=sys.stderr)
                continue
            tensors = load(path)
            cells = [f"{name.removeprefix('actor.')}: {spread(*tensors[name]):.3f}" for name in TENSORS if name in tensors]
            print(f"{os.path.basename(run)}  " + "  ".join(cells))


if __name__ == "__main__":
    main()
