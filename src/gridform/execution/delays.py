"""Seeded delay models: how long each move of each robot really takes.

A robot moves at ``speed`` cells per time unit (nominal 1), so a move lasts
``1 / speed`` times a jitter factor drawn from ``[1, 1 + jitter]``; before a move,
with probability ``p_stall``, the robot stalls (waits on its cell) for a length
drawn from the stall distribution; and each robot may start late, by a time
drawn from ``[0, late_start]``. Every number comes from one
:class:`numpy.random.Generator` in a fixed order (speeds, late starts, stall
flags, stall lengths, jitters), so a seed gives the same realisation on every
machine, and the realisation does not depend on the order in which an executor
processes events.

Examples
--------
>>> d = sample_delays(DelayModel(p_stall=0.5), n_agents=2, n_moves=4, rng=0)
>>> d.duration.tolist()
[1.0, 1.0, 1.0, 1.0]
>>> (d.stall > 0).sum() > 0
np.True_
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._checks import as_choice, as_int, as_real
from .._typing import RngLike
from ..exceptions import InvalidInputError

__all__ = ["NO_DELAY", "DelayModel", "Delays", "delay_model", "sample_delays"]


_DISTRIBUTIONS = ("exponential", "uniform", "fixed")


@dataclass(frozen=True)
class DelayModel:
    """The parameters of the random delays of an execution.

    Attributes
    ----------
    p_stall : float
        Probability in ``[0, 1]`` that a robot stalls before a move.
    stall_mean : float
        Mean stall length in time units (> 0).
    stall_distribution : {'exponential', 'uniform', 'fixed'}
        Stall lengths: exponential with that mean, uniform on ``[0, 2 mean]``, or
        always ``stall_mean``.
    jitter : float
        Each move lasts its nominal time times a factor uniform on ``[1, 1 + jitter]``.
    speed_min, speed_max : float
        Each robot's speed (cells per time unit) is uniform on this range
        (``0 < speed_min <= speed_max``); default 1, 1 (all robots nominal).
    late_start : float
        Each robot starts at a time uniform on ``[0, late_start]``.

    Examples
    --------
    >>> DelayModel(p_stall=0.1).p_stall
    0.1
    >>> DelayModel(p_stall=1.5)
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: p_stall must be in [0, 1], got 1.5
    """

    p_stall: float = 0.0
    stall_mean: float = 1.0
    stall_distribution: Literal["exponential", "uniform", "fixed"] = "exponential"
    jitter: float = 0.0
    speed_min: float = 1.0
    speed_max: float = 1.0
    late_start: float = 0.0

    def __post_init__(self) -> None:
        checked = {
            "p_stall": as_real(self.p_stall, "p_stall", low=0, high=1),
            "stall_mean": as_real(self.stall_mean, "stall_mean", low=0, low_open=True),
            "jitter": as_real(self.jitter, "jitter", low=0),
            "late_start": as_real(self.late_start, "late_start", low=0),
            "speed_min": as_real(self.speed_min, "speed_min", low=0, low_open=True),
            "speed_max": as_real(self.speed_max, "speed_max"),
        }
        as_choice(self.stall_distribution, "stall_distribution", _DISTRIBUTIONS)
        for name, value in checked.items():  # plain floats (numpy's too): JSON-ready
            object.__setattr__(self, name, value)
        if self.speed_max < self.speed_min:
            raise InvalidInputError(
                f"speeds must satisfy 0 < speed_min <= speed_max, got {self.speed_min}, "
                f"{self.speed_max}"
            )

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-ready dict (the ``delay`` field of an execution file)."""
        return asdict(self)


NO_DELAY = DelayModel()


def delay_model(p: float = 0.0, **kwargs: Any) -> DelayModel:
    """A :class:`DelayModel` with stall probability ``p`` (the CLI's ``--delay P``).

    Parameters
    ----------
    p : float
        Probability that a move stalls (``p_stall``).
    **kwargs
        The other fields of :class:`DelayModel`.

    Examples
    --------
    >>> delay_model(0.3, jitter=0.2)
    DelayModel(p_stall=0.3, stall_mean=1.0, stall_distribution='exponential', jitter=0.2, \
speed_min=1.0, speed_max=1.0, late_start=0.0)
    """
    return DelayModel(p_stall=p, **kwargs)


@dataclass(frozen=True)
class Delays:
    """One realisation of a delay model for a plan's moves.

    Attributes
    ----------
    speed, late : (N,) float arrays
        Each robot's speed and start time.
    stall, duration : (M,) float arrays
        Each move's stall before it (0 for none) and its duration.
    """

    speed: NDArray[np.float64]
    late: NDArray[np.float64]
    stall: NDArray[np.float64]
    duration: NDArray[np.float64]


def sample_delays(
    model: DelayModel,
    *,
    n_agents: int,
    n_moves: int,
    move_agent: NDArray[np.int64] | None = None,
    rng: RngLike = None,
) -> Delays:
    """Draw the speeds, late starts, stalls and durations of one execution.

    Parameters
    ----------
    model : DelayModel
    n_agents, n_moves : int
    move_agent : (M,) int array, optional
        The robot of each move (for the durations ``1 / speed``); default: all
        speeds 1 (only allowed when ``speed_min == speed_max == 1``).
    rng : int, Generator or None
        Seed or generator.

    Examples
    --------
    >>> m = DelayModel(speed_min=0.5, speed_max=0.5)
    >>> sample_delays(m, n_agents=1, n_moves=2, move_agent=np.array([0, 0]), rng=1).duration
    array([2., 2.])
    """
    if not isinstance(model, DelayModel):
        raise InvalidInputError(f"model must be a DelayModel, got {type(model).__name__}")
    n_agents = as_int(n_agents, "n_agents", minimum=0)
    n_moves = as_int(n_moves, "n_moves", minimum=0)
    gen = np.random.default_rng(rng)
    speed = gen.uniform(model.speed_min, model.speed_max, n_agents)
    if model.speed_min == model.speed_max:
        speed = np.full(n_agents, float(model.speed_min))
    late = gen.uniform(0.0, model.late_start, n_agents) if model.late_start > 0 else None
    stalled = gen.random(n_moves) < model.p_stall
    if model.stall_distribution == "exponential":
        length = gen.exponential(model.stall_mean, n_moves)
    elif model.stall_distribution == "uniform":
        length = gen.uniform(0.0, 2 * model.stall_mean, n_moves)
    else:
        length = np.full(n_moves, model.stall_mean)
    factor = 1.0 + model.jitter * gen.random(n_moves)
    if move_agent is None:
        if np.any(speed != 1.0):
            raise InvalidInputError("move_agent is needed when robots have different speeds")
        move_agent = np.zeros(n_moves, dtype=np.int64)
        speed_of_move = np.ones(n_moves)
    else:
        speed_of_move = speed[move_agent]
    return Delays(
        speed=speed,
        late=np.zeros(n_agents) if late is None else late,
        stall=np.where(stalled, length, 0.0),
        duration=factor / speed_of_move,
    )
