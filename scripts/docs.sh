#!/usr/bin/env bash
# The documentation, built and checked (CI runs this after scripts/test.sh, which makes the
# Python environment target/py with the package and the pinned tools installed):
# 1. README.md is a front page: at most 250 lines and 25 KB, no dates, commit hashes or issue
#    numbers (they belong in the book), and every relative link in it leads to a file;
# 2. the book (mkdocs.yml, docs/) with every internal link, anchor and image checked
#    (MkDocs' strict mode turns each broken one into an error) -> target/book;
# 3. the Rust API with rustdoc's warnings denied -> target/doc;
# 4. the Python API from its docstrings (pdoc) -> target/book-python;
# 5. the type stubs checked against the built extension module (mypy's stubtest).
# The key reference is checked by `cargo test` (crates/fireswarm-experiment/tests/keys_reference.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
py="${FIRESWARM_PYTHON:-$PWD/target/py/bin/python}"

"$py" scripts/check_readme.py README.md
# Not --quiet: MkDocs then hides the warnings that strict mode would abort on.
"$py" -m mkdocs build --strict --config-file mkdocs.yml
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
"$py" -m pdoc --docformat markdown fireswarm -o target/book-python
"$py" -m mypy.stubtest fireswarm._fireswarm --allowlist python/stubtest-allowlist.txt
echo "scripts/docs.sh: README, book (target/book), rustdoc (target/doc), Python API (target/book-python) and stubs: ok"
