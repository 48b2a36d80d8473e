"""The matrix discrete-event model of Section III-B and the engines that run it.

* :mod:`~gridform.des.model` — jobs, resources, rules; ``Fv, Sv, Fr, Sr, F, S``.
* :mod:`~gridform.des.dispatching` — Algorithm 1: ``D_x``, ``Fd, Sd, u_d(0)``.
* :mod:`~gridform.des.algebra` — the and/or algebra of eqs. (3)–(5).
* :mod:`~gridform.des.engine` — the reference matrix engine and the fast one.
"""

from __future__ import annotations

from .dispatching import control_matrices, lbfs_distances, rule_distance_matrix
from .engine import EngineResult, Wait, run_engine, run_fast_engine, run_matrix_engine
from .model import DESModel, build_model

__all__ = [
    "DESModel",
    "EngineResult",
    "Wait",
    "build_model",
    "control_matrices",
    "lbfs_distances",
    "rule_distance_matrix",
    "run_engine",
    "run_fast_engine",
    "run_matrix_engine",
]
