"""Runs and comparisons from Python, made by the same Rust code as ``fireswarm run`` and
``fireswarm compare``, and run folders read back: the summary as a dict, ``metrics.csv`` and
``trajectories.csv`` as numpy columns (docs/getting-started.md, "The run folder")."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from . import _fireswarm
from .overrides import Overrides, as_overrides

#: The methods a run can fly, in table order (the Rust crate's list).
METHODS: tuple[str, ...] = tuple(_fireswarm.methods())
#: The methods a comparison runs when none are named: the paper's comparison and the shared
#: policy (the robust rules are for fleets with faulty clients: name them).
COMPARED: tuple[str, ...] = tuple(_fireswarm.compared_methods())
#: The names of the files in run and comparison folders, by role (``FILES["summary"]`` is
#: ``summary.json``; the Rust crate's ``files`` module).
FILES: dict[str, str] = dict(_fireswarm.run_files())


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file (not a finished fireswarm folder?)") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None


def read_columns(path: str | Path) -> dict[str, np.ndarray]:
    """A numeric CSV file with a header as ``{column: float64 array}`` (empty cells are NaN)."""
    path = Path(path)
    try:
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    if not rows:
        raise ValueError(f"{path}: empty (expected a header line)")
    header, body = rows[0], rows[1:]
    for k, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise ValueError(f"{path}: line {k}: {len(r)} fields, the header has {len(header)} (truncated file?)")
    out = {}
    for j, name in enumerate(header):
        try:
            out[name] = np.array([float(r[j]) if r[j] != "" else np.nan for r in body], dtype=np.float64)
        except ValueError:
            raise ValueError(f"{path}: column `{name}`: not a number in some row") from None
    return out


@dataclass
class Run:
    """A run folder read back. ``summary`` is ``summary.json``; the CSV files are read when
    first asked for."""

    path: Path
    summary: dict[str, Any]
    config_toml: str
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def eval(self) -> dict[str, Any]:
        """The evaluation figures (``summary["eval"]``)."""
        return self.summary["eval"]

    @property
    def metrics(self) -> dict[str, np.ndarray]:
        """``metrics.csv``, one entry per training episode (empty for the geometric controller)."""
        if "metrics" not in self._cache:
            p = self.path / FILES["metrics"]
            self._cache["metrics"] = read_columns(p) if p.exists() else {}
        return self._cache["metrics"]

    @property
    def trajectories(self) -> dict[str, np.ndarray]:
        """``trajectories.csv``: every evaluation step of every UAV."""
        if "trajectories" not in self._cache:
            self._cache["trajectories"] = read_columns(self.path / FILES["trajectories"])
        return self._cache["trajectories"]

    @property
    def federation(self) -> list[dict[str, Any]]:
        """``federation.jsonl``, one dict per round (empty without federation)."""
        p = self.path / FILES["federation"]
        if not p.exists():
            return []
        return [json.loads(line) for line in p.read_text().splitlines() if line.strip()]


def load_run(path: str | Path) -> Run:
    """Reads a run folder (``fireswarm run``, :func:`run`, or one of a comparison's)."""
    path = Path(path)
    if not path.is_dir():
        raise ValueError(f"{path}: not a folder")
    summary = _read_json(path / FILES["summary"])
    if not isinstance(summary, dict) or "eval" not in summary:
        raise ValueError(f"{path / FILES['summary']}: not a run summary (no `eval`)")
    config = path / FILES["config"]
    if not config.is_file():
        raise ValueError(f"{config}: no such file (not a run folder?)")
    return Run(path=path, summary=summary, config_toml=config.read_text())


def run(
    scenario: str = "paper-5uav",
    method: str = "geometric",
    seed: int = 0,
    episodes: int | None = None,
    eval_episodes: int | None = None,
    out: str | Path | None = None,
    overrides: Overrides = None,
    resume: bool = False,
    quiet: bool = True,
) -> Run:
    """Trains (for a learning method), evaluates and writes a run folder, as ``fireswarm run``
    does; returns it read back. ``out`` defaults to ``runs/SCENARIO-METHOD-seedS``."""
    path, _summary = _fireswarm.run(
        scenario,
        method,
        seed,
        None if out is None else str(out),
        as_overrides(overrides),
        episodes=episodes,
        eval_episodes=eval_episodes,
        resume=resume,
        quiet=quiet,
    )
    return load_run(path)


def evaluate_learners(
    scenario: str,
    method: str,
    seed: int,
    learners: Sequence[Any],
    out: str | Path,
    overrides: Overrides = None,
    episodes: int | None = None,
    quiet: bool = True,
) -> Run:
    """The run folder that ``fireswarm run SCENARIO --method METHOD --seed SEED`` writes after
    its training, from learners trained elsewhere — :class:`fireswarm.UavLearner` objects or
    their ``state()`` dicts, in agent order: the same ``summary.json`` for the same learners.
    ``episodes`` is the training they stand for (``train.episodes`` in its ``config.toml``)."""
    states = [lr.state() if hasattr(lr, "state") else lr for lr in learners]
    path = _fireswarm.evaluate_learners(
        scenario, method, seed, states, str(out), as_overrides(overrides), episodes=episodes, quiet=quiet
    )
    return load_run(path)


def replay(
    folder: str | Path | Run,
    out: str | Path | None = None,
    episode: int = 0,
    seed: int | None = None,
    gif: str | Path | None = None,
    fps: int = 10,
    width: int = 480,
    every: int = 3,
    quiet: bool = True,
) -> list[Path]:
    """``fireswarm replay``: an evaluation episode of a run folder (or, for a comparison
    folder, of every method on ``seed`` side by side) as one self-contained web page — by
    default ``FOLDER/replay-episodeK.html`` — and/or, with ``gif``, an animated GIF. Drawn from
    the folder's own files; returns the paths written."""
    path = folder.path if isinstance(folder, Run) else Path(folder)
    written = _fireswarm.replay(
        str(path), episode, seed, None if out is None else str(out), None if gif is None else str(gif),
        fps, width, every, quiet,
    )  # fmt: skip
    return [Path(p) for p, _ in written]


@dataclass
class Comparison:
    """A comparison folder read back: ``results`` is ``results.json``."""

    path: Path
    results: dict[str, Any]

    def run(self, method: str, seed: int, variant: str = "") -> Run:
        """One of its runs."""
        return load_run(self.path / FILES["runs"] / _fireswarm.run_folder_name(variant, method, seed))


def load_comparison(path: str | Path) -> Comparison:
    """Reads a comparison folder (``fireswarm compare`` or :func:`compare`)."""
    path = Path(path)
    return Comparison(path=path, results=_read_json(path / FILES["results_json"]))


def compare(
    scenario: str = "paper-5uav",
    methods: Sequence[str] = COMPARED,
    seeds: int = 5,
    first_seed: int = 0,
    episodes: int | None = None,
    overrides: Overrides = None,
    variants: Sequence[str] = (),
    out: str | Path | None = None,
    jobs: int | None = None,
    resume: bool = False,
    quiet: bool = True,
    engine: str = "local",
    address: str | None = None,
    runner: Callable[[dict[str, Any]], None] | None = None,
    suite: str | None = None,
) -> Comparison:
    """Every method on every seed (and variant), then the table over seeds, as
    ``fireswarm compare`` does. ``engine="local"`` flies the runs in this process, ``jobs``
    at a time (default: one per core); ``engine="ray"`` sends each run to a Ray cluster
    (``address``, e.g. ``"auto"`` or ``"HOST:6379"``) and tabulates what comes back, the same
    ``results.json`` for the same seeds (timings aside). A ``runner(job)`` of your own may
    stand in for either. ``suite`` (a file or a name under ``scenarios/suites/``) also flies every
    run on that fire suite beside the geometric controller (``suite-NAME.md``)."""
    if isinstance(methods, str):
        methods = [m.strip() for m in methods.split(",") if m.strip()]
    if runner is None and engine == "ray":
        from .ray_engine import RayRunner

        runner = RayRunner(address)
        if jobs is None:
            # Every run in flight at once; the cluster's scheduler decides where and when.
            jobs = len(methods) * seeds * max(1, len(variants))
    elif engine not in ("local", "ray"):
        raise ValueError(f"engine: `{engine}`: expected 'local' or 'ray'")
    path = _fireswarm.compare(
        scenario,
        list(methods),
        seeds,
        first_seed,
        as_overrides(overrides),
        list(variants),
        out=None if out is None else str(out),
        episodes=episodes,
        jobs=jobs,
        resume=resume,
        quiet=quiet,
        runner=runner,
        suite=suite,
    )
    return load_comparison(path)
