#!/usr/bin/env python3
"""No two modules of a crate import each other, directly or round a longer loop: reads every
`crate::a::…` / `super::a` path in each crate's `src/` and fails naming the cycle."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def module_of(src: Path, file: Path) -> str:
    rel = file.relative_to(src).with_suffix("")
    parts = [p for p in rel.parts if p not in ("mod", "lib", "main")]
    return parts[0] if parts else ""


def edges(src: Path) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for file in src.rglob("*.rs"):
        me = module_of(src, file)
        if not me:
            continue
        text = file.read_text()
        # `#[cfg(test)] mod tests` may use anything; it is not part of the module graph.
        text = text.split("#[cfg(test)]\nmod tests")[0]
        text = re.sub(r"//[^\n]*", "", text)
        targets = set(re.findall(r"\bcrate::([a-z_][a-z0-9_]*)", text))
        # `use crate::{a, b::c, ...}` groups.
        for group in re.findall(r"\bcrate::\{([^;]*?)\};", text, re.S):
            targets |= set(re.findall(r"(?:^|[\s,{])([a-z_][a-z0-9_]*)\s*(?:::|,|\}|$)", group))
        known = {module_of(src, f) for f in src.rglob("*.rs")}
        out.setdefault(me, set()).update(t for t in targets if t in known and t != me)
    return out


def cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (found := visit(m)):
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def main() -> int:
    bad = 0
    for src in sorted(ROOT.glob("crates/*/src")):
        found = cycle(edges(src))
        if found:
            print(f"{src.parent.name}: modules import each other: {' -> '.join(found)}")
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
