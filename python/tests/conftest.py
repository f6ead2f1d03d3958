from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture(scope="session")
def small() -> str:
    """The small test scenario's path."""
    return str(HERE / "small.toml")


# Learning runs in tests: a few short episodes, small batches.
QUICK = {"ddpg.warmup_steps": 100, "ddpg.batch": 16}
# Learners trained apart (one per process or thread) keep their last parameters, so the runs
# they are compared with keep theirs too (`train.select`).
APART = {**QUICK, "train.select": "last"}
