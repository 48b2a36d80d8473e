"""What a trajectory alone fixes: its makespan, sum of costs, waiting steps and moves.

The planners (:mod:`gridform.transition`, :mod:`gridform.optimal`) fill their
metrics from these; the independent validator counts for itself.
"""

from __future__ import annotations

from typing import TypedDict

import numpy as np

from ._typing import Trajectory

__all__ = ["arrival_costs", "trajectory_costs"]


class TrajectoryCosts(TypedDict):
    """The costs of a trajectory, keyed as :class:`~gridform.transition.TransitionMetrics`.

    Attributes
    ----------
    makespan : int
        The last step ``T``.
    sum_of_costs : int
        Sum over agents of the step at which each reaches its final cell for good.
    waiting_steps : int
        Steps the agents wait before they arrive, summed over agents.
    moves : int
        Number of cell changes.
    """

    makespan: int
    sum_of_costs: int
    waiting_steps: int
    moves: int


def trajectory_costs(traj: Trajectory) -> TrajectoryCosts:
    """Makespan, sum of costs, waiting steps and moves of a ``(T+1, N, 2)`` trajectory.

    Parameters
    ----------
    traj : (T+1, N, 2) int array
        The cells of every agent at every step.

    Returns
    -------
    TrajectoryCosts

    Examples
    --------
    >>> traj = np.array([[[0, 0], [1, 1]], [[0, 1], [1, 1]], [[0, 1], [1, 2]]])
    >>> trajectory_costs(traj)
    {'makespan': 2, 'sum_of_costs': 3, 'waiting_steps': 1, 'moves': 2}
    """
    soc, waiting, moves = arrival_costs(traj)
    return TrajectoryCosts(
        makespan=len(traj) - 1, sum_of_costs=soc, waiting_steps=waiting, moves=moves
    )


def arrival_costs(traj: Trajectory) -> tuple[int, int, int]:
    """Sum of costs (every agent's last arrival), waiting steps and moves.

    Parameters
    ----------
    traj : (T+1, N, 2) int array
        The cells of every agent at every step.

    Returns
    -------
    (int, int, int)
        The sum of costs, the waiting steps and the moves.
    """
    T = len(traj) - 1
    if T == 0:
        return 0, 0, 0
    changed = np.any(traj[1:] != traj[:-1], axis=2)  # (T, N)
    moves = int(changed.sum())
    any_move = changed.any(axis=0)
    last = T - np.argmax(changed[::-1], axis=0)  # last step with a change
    arrival = np.where(any_move, last, 0)
    soc = int(arrival.sum())
    waiting = int((arrival - changed.sum(axis=0)).sum())
    return soc, waiting, moves
