"""The federation server's side (SPEC §6) for strategies written in Python — the Flower app's
among them: the same Rust code as the in-process trainer's rounds (``fireswarm_learn::
federation``), so a round computed here equals one computed there.

A client's parameters are ``{name: float32 array}`` (names like ``actor.head.v_d.weight``; a
scope selects them: :func:`scope_includes`). :func:`round` weights the clients (``fedavg``:
``w_i ∝ n_i``; ``weighted``, the paper's eq. 12: ``w_i ∝ exp(-dev_i / sigma)``, normalised
with log-sum-exp), leaves out every client whose parameters are missing, misshapen or
non-finite (the reason is in the report), and returns the weighted mean; the robust rules
(``median``, ``trimmed_mean`` with ``trim``, ``krum`` with ``krum_f``) ignore the inputs and
combine the valid clients alike. A global model that is not finite, or holds a value above
1 000 in size, is refused (``skipped``). Each client then :func:`blend` s toward it by ``tau_g``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _fireswarm


def log_weights(inputs: Sequence[float], rule: str = "weighted", sigma: float = 0.5) -> list[float]:
    """Each client's log-weight: ``ln n_i`` (``fedavg``), ``-dev_i / sigma`` (``weighted``), 0
    for every client that flew (the robust rules); NaN (a client without an input) leaves
    that client out."""
    return _fireswarm.log_weights([float(x) for x in inputs], rule, sigma)


def round_input(message: tuple[Mapping[str, Any], float, float], rule: str = "weighted") -> float:
    """A client's weight input from its ``UavLearner.round_message()``: its mean deviation
    for ``weighted``, its replay size for ``fedavg`` (chosen by the Rust rule, as every
    server of the project chooses it)."""
    return _fireswarm.round_input(rule, float(message[1]), float(message[2]))


def scope_includes(scope: str, name: str) -> bool:
    """Whether parameter ``name`` is federated under ``scope`` (``paper``, ``actor``, ``all``)."""
    return _fireswarm.scope_includes(scope, name)


def round(
    template: Mapping[str, Sequence[int]],
    clients: Sequence[Mapping[str, Any]],
    inputs: Sequence[float],
    rule: str = "weighted",
    sigma: float = 0.5,
    trim: float = 0.2,
    krum_f: int = 1,
) -> tuple[dict[str, np.ndarray] | None, dict[str, Any]]:
    """One round over ``clients`` (one parameter dict and one input each: ``n_i`` or
    ``dev_i``). ``template`` names the federated parameters and their shapes. Returns
    ``(global, report)``; ``global`` is ``None`` when no client is valid."""
    lw = log_weights(inputs, rule, sigma)
    params = [{k: np.ascontiguousarray(v, dtype=np.float32) for k, v in c.items()} for c in clients]
    return _fireswarm.aggregate({k: list(s) for k, s in template.items()}, params, lw, rule, trim, krum_f)


def blend(local: np.ndarray, global_: np.ndarray, tau_g: float) -> np.ndarray:
    """``(1 - tau_g) local + tau_g global``, in float32 as the trainer computes it."""
    return _fireswarm.blend(
        np.ascontiguousarray(local, dtype=np.float32), np.ascontiguousarray(global_, dtype=np.float32), tau_g
    )


def hold_round(
    messages: Sequence[tuple[Mapping[str, Any], float, float]],
    rule: str = "weighted",
    sigma: float = 0.5,
    template: Mapping[str, Sequence[int]] | None = None,
    trim: float = 0.2,
    krum_f: int = 1,
) -> tuple[dict[str, np.ndarray] | None, dict[str, Any]]:
    """A round over the ``UavLearner.round_message()`` of each client taking part, in agent
    order: ``(parameters, mean deviation, replay size)``. ``template`` (default: the first
    client's shapes) names the federated parameters; ``weighted`` weighs by the deviations,
    ``fedavg`` by the replay sizes. Returns ``(global, report)`` as :func:`round`; the
    report's indices are positions in ``messages``."""
    if not messages:
        return None, {"included": [], "excluded": [], "weights": [], "skipped": "no clients"}
    if template is None:
        template = {k: np.shape(v) for k, v in messages[0][0].items()}
    inputs = [round_input(m, rule) for m in messages]
    return round(template, [m[0] for m in messages], inputs, rule=rule, sigma=sigma, trim=trim, krum_f=krum_f)
