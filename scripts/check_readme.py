"""README.md as a front page (scripts/docs.sh): short, free of dated work logs, links that lead somewhere.

Exits 1 naming every line that breaks a rule.
"""

import re
import sys
from pathlib import Path

MAX_LINES = 250
MAX_BYTES = 25 * 1024
# What belongs in the book's logs, not on the front page.
RULES = [
    ("a date", re.compile(r"\b(19|20)\d\d-\d\d(-\d\d)?\b")),
    ("a commit hash", re.compile(r"\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")),
    ("an issue number", re.compile(r"(?i)\bissues? \d+|(?<![\w&])#\d+\b")),
]
LINK = re.compile(r"\]\(([^)\s]+)\)")


def problems(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    out = []
    lines = text.splitlines()
    if len(lines) > MAX_LINES:
        out.append(f"{path}: {len(lines)} lines, more than {MAX_LINES}")
    size = len(text.encode("utf-8"))
    if size > MAX_BYTES:
        out.append(f"{path}: {size} bytes, more than {MAX_BYTES}")
    for number, line in enumerate(lines, 1):
        for what, pattern in RULES:
            match = pattern.search(line)
            if match:
                out.append(f"{path}:{number}: {what} ({match.group(0)!r}); move it into the book")
        for target in LINK.findall(line):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue
            if not (path.parent / target.split("#")[0]).exists():
                out.append(f"{path}:{number}: link to {target}, which does not exist")
    return out


if __name__ == "__main__":
    found = [p for arg in sys.argv[1:] for p in problems(Path(arg))]
    for p in found:
        print(p, file=sys.stderr)
    sys.exit(1 if found else 0)
