"""Memory and time limits: refuse a job that cannot fit, stop one that runs too long.

Memory. Before a job allocates its arrays, :func:`transition_memory` estimates the
bytes it needs from its sizes alone (grid cells, agents, ``N x N`` matrices, kept
distance fields, trajectory), and :func:`check_memory` raises
:class:`~gridform.exceptions.ResourceLimitError` (exit 2 on the command line) when
that exceeds the limit, naming the size, the limit and how to raise it. The limit
is ``max_memory=`` in the API and ``--max-memory`` on the command line; by default
:data:`DEFAULT_FRACTION` of the machine's physical memory (``os.sysconf``; 8 GiB
where the system does not say). ``math.inf`` (``--max-memory none``) turns the
check off. The command line sets the limit for everything it calls with
:func:`memory_limit`; a ``max_memory=`` argument wins over it.

The estimates are per-element costs measured on this package's own pipeline
(peak resident memory of ``plan_transition`` on open grids and random maps, up to
1600 agents and 10^6 cells; ``benchmarks/bench_memory.py`` prints them beside the
estimate), rounded up. They are meant to refuse jobs that would need several
times the machine, not to predict the last megabyte.

Time. :class:`Deadline` is a point on the monotonic clock (``time.perf_counter``)
that the long loops check between their steps. A step that cannot be interrupted
and may take long (a dense ``N x N`` assignment) is refused up front instead:
:func:`check_time` raises :class:`~gridform.exceptions.TimeLimitError` when its
estimated time exceeds what is left of the deadline in force
(:func:`deadline_in_force`, set by :func:`gridform.transition.plan_transition`).

Examples
--------
>>> parse_size("512M"), parse_size("2G"), parse_size("none")
(536870912, 2147483648, inf)
>>> check_memory(10**6, 10**9, what="a test")
>>> check_memory(10**12, 10**9, what="a plan")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gridform.exceptions.ResourceLimitError: a plan needs about 931.3 GiB, over the memory limit ...
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import time
from collections.abc import Iterator
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any

from .exceptions import InvalidInputError, ResourceLimitError, TimeLimitError

__all__ = [
    "DEFAULT_FRACTION",
    "DENSE_ASSIGNMENT_SECONDS",
    "UNINTERRUPTIBLE_FLOOR_SECONDS",
    "Deadline",
    "check_memory",
    "check_time",
    "deadline_in_force",
    "default_max_memory",
    "format_size",
    "memory_limit",
    "parse_size",
    "physical_memory",
    "resolve_max_memory",
    "simulation_memory",
    "transition_memory",
    "window_fields_memory",
]

#: the default limit is this fraction of the machine's physical memory
DEFAULT_FRACTION = 0.5

#: what any plan needs first: scipy's modules, imported while planning (measured
#: about 45 MiB on 200 agents), and numpy's working arrays
BASE_BYTES = 64 << 20
#: bytes per grid cell, open grid (L1 distances): O, its complement, masks
BYTES_PER_CELL_L1 = 8
#: ... with obstacles (BFS): the free-cell graph (CSR, node index), labels, fields' rows
BYTES_PER_CELL_BFS = 96
#: bytes per (agent, target) pair of the dense assignment (cost, weights, copies, scipy)
BYTES_PER_PAIR = 80
#: pairs per agent on the sparse path (measured: about 100 for 10,000 agents on
#: Paris_1_256, ``docs/architecture.md``), rounded up
SPARSE_PAIRS_PER_AGENT = 512
#: seconds per ``N**3`` of a dense ``N x N`` linear sum assignment (scipy's): measured
#: 0.14-0.21 ns at N = 300..4000 on grid distances with the tie-breaking weights of
#: ``assign_targets`` (1200: 0.25 s, 2400: 2.0 s, 4000: 12 s, on a loaded 2-core
#: machine), rounded up; :func:`check_time` refuses one that cannot end in time
DENSE_ASSIGNMENT_SECONDS = 0.25e-9
#: :func:`check_time` lets a step estimated under this many seconds run even past the
#: deadline (a 340 x 340 dense assignment; the deadline checks that follow it stop the
#: run with their own message)
UNINTERRUPTIBLE_FLOOR_SECONDS = 0.01
#: bytes per (agent, step) of the trajectory, paths and the model
BYTES_PER_AGENT_STEP = 64
#: bytes per arc of the exact time-expanded model (network, linear model, solver;
#: measured 420-500 on column -> line, N = 15..40, both rules)
BYTES_PER_ARC = 600
#: the targets' BFS fields are kept for path allocation when they fit in this many
#: bytes (:mod:`gridform.searches`)
FIELD_CACHE_BYTES = 1 << 30
#: searches run in chunks of this many targets, one float64 row of the free cells each
SEARCH_CHUNK = 64

_limit: ContextVar[float | None] = ContextVar("gridform_max_memory", default=None)


def physical_memory() -> int:
    """The machine's physical memory in bytes (``os.sysconf``; 8 GiB if unknown).

    >>> physical_memory() > 0
    True
    """
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return 8 << 30
    return int(pages * size) if pages > 0 and size > 0 else 8 << 30


def default_max_memory() -> float:
    """The limit in force: the one set by :func:`memory_limit`, else the default fraction."""
    set_limit = _limit.get()
    return set_limit if set_limit is not None else DEFAULT_FRACTION * physical_memory()


@contextlib.contextmanager
def memory_limit(max_memory: float | None) -> Iterator[None]:
    """Use ``max_memory`` bytes (``None``: the default) as the limit inside the block.

    Parameters
    ----------
    max_memory : float or None
        Bytes (``math.inf``: no limit).

    Examples
    --------
    >>> with memory_limit(1e9):
    ...     default_max_memory()
    1000000000.0
    """
    token = _limit.set(None if max_memory is None else float(max_memory))
    try:
        yield
    finally:
        _limit.reset(token)


def resolve_max_memory(max_memory: Any, name: str = "max_memory") -> float:
    """``max_memory`` checked (bytes ``> 0``, or ``math.inf``), or the limit in force.

    Parameters
    ----------
    max_memory : float, int, str or None
        Bytes, a size (:func:`parse_size`), or None for the limit in force.
    name : str
        The argument's name, for the message.
    """
    if max_memory is None:
        return default_max_memory()
    if isinstance(max_memory, str):
        return float(parse_size(max_memory, name))
    ok = isinstance(max_memory, (int, float)) and not isinstance(max_memory, bool)
    if not ok or math.isnan(max_memory) or not max_memory > 0:
        raise InvalidInputError(f"{name} must be a number of bytes > 0 or inf, got {max_memory!r}")
    return float(max_memory)


_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def parse_size(text: str, name: str = "--max-memory") -> float:
    """A size such as ``"512M"``, ``"1.5G"``, ``"64GiB"``, ``"1000000"`` (bytes), ``"none"``.

    Units are binary (K = 1024). ``none`` (or ``inf``) means no limit.

    Parameters
    ----------
    text : str
        The size.
    name : str
        The option's name, for the message.
    """
    t = str(text).strip().upper()
    if t in ("NONE", "INF", "UNLIMITED"):
        return math.inf
    m = re.fullmatch(r"(\d+(?:\.\d*)?|\.\d+)\s*([KMGT]?)(?:I?B)?", t)
    if not m or float(m.group(1)) <= 0:
        raise InvalidInputError(
            f"{name} must be a size > 0 such as 512M, 8G or 1.5T, or none, got {text!r}"
        )
    return int(float(m.group(1)) * _UNITS[m.group(2)])


def format_size(n: float) -> str:
    """``n`` bytes for people.

    Parameters
    ----------
    n : float
        Bytes (``inf``: no limit).

    Examples
    --------
    >>> format_size(3 << 30), format_size(1536), format_size(float("inf"))
    ('3.0 GiB', '1.5 KiB', 'no limit')
    """
    if not math.isfinite(n):
        return "no limit"
    for unit, size in (("PiB", 1 << 50), ("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20)):
        if n >= size:
            return f"{n / size:.1f} {unit}" if n < 1024 * size else f"{n / size:.3g} {unit}"
    return f"{n / 1024:.1f} KiB" if n >= 1024 else f"{int(n)} B"


def transition_memory(
    shape: tuple[int, ...],
    n_agents: int,
    *,
    bfs: bool,
    dense_pairs: bool = True,
    span: int | None = None,
    radius: int = 0,
) -> int:
    """Estimated peak bytes of :func:`gridform.transition.plan_transition`.

    Parameters
    ----------
    shape : (int, int) or (int, int, int)
        The grid ``(R, C)`` or ``(L, R, C)`` (Python integers: no overflow however large).
    n_agents : int
        ``N``.
    bfs : bool
        BFS distances on the free cells (obstacles) instead of L1.
    dense_pairs : bool
        The assignment holds ``N x N`` matrices (every path but the sparse one of
        more than ``SPARSE_ABOVE`` agents with BFS; that one holds ``O(N k)`` pairs,
        counted here as ``SPARSE_PAIRS_PER_AGENT`` per agent, and no whole-map
        fields: its targets' fields are windows, :func:`window_fields_memory`).
    span : int, optional
        A stand-in for the makespan: rows plus columns of the box around the start
        and target cells (the longest L1 path; default ``R + C``). The sparse path
        is checked twice (:func:`gridform.transition.plan_transition`): up front
        without the steps (``span=0``), and once its bottleneck ``b`` is proven
        with ``span = radius = b`` (a lower bound of the makespan, and the radius
        of the fields the paths are read off), before those fields are searched.
    radius : int
        The sparse path's window fields: every target's field on the square of
        side ``2 radius + 1`` around it (:func:`window_fields_memory`); 0: none yet.

    Examples
    --------
    >>> format_size(transition_memory((41, 41), 20, bfs=False))
    '64.1 MiB'
    >>> format_size(transition_memory((40001, 40001), 20000, bfs=False))
    '137.2 GiB'

    100,000 agents on a 1024 x 1024 map (the sparse path), up front and at a
    bottleneck of 60:

    >>> grid = (1024, 1024)
    >>> format_size(transition_memory(grid, 100_000, bfs=True, dense_pairs=False, span=0))
    '4.0 GiB'
    >>> format_size(transition_memory(grid, 100_000, bfs=True, dense_pairs=False,
    ...                               span=60, radius=60))
    '7.1 GiB'
    """
    n = int(n_agents)
    cells = 1
    for v in shape:  # 3-D: (L, R, C)
        cells *= int(v)
    total = BASE_BYTES + cells * (BYTES_PER_CELL_BFS if bfs else BYTES_PER_CELL_L1)
    total += n * (n if dense_pairs else SPARSE_PAIRS_PER_AGENT) * BYTES_PER_PAIR
    if bfs and dense_pairs:
        # one chunk of searches (float64 rows), and the kept fields (uint16, capped)
        total += min(n, SEARCH_CHUNK) * cells * 8 + min(n * cells * 2, FIELD_CACHE_BYTES)
    elif bfs:  # the sparse path: the targets' fields on windows
        total += window_fields_memory(shape, n, radius)
    steps = sum(int(v) for v in shape) if span is None else int(span)  # the makespan, roughly
    total += n * steps * BYTES_PER_AGENT_STEP
    return total


def window_fields_memory(shape: tuple[int, ...], n_agents: int, radius: int) -> int:
    """Bytes of the sparse path's target fields searched up to ``radius``.

    Each of the ``n_agents`` targets keeps its BFS field on the square (3-D: cubic)
    window of side ``2 radius + 1`` around it (clipped to the grid), in the smallest
    unsigned type that holds ``radius`` (``_sparse_assignment.WindowFields``), twice
    over while a search replaces the fields of a smaller radius.

    Parameters
    ----------
    shape : (int, int) or (int, int, int)
        The grid.
    n_agents : int
        The targets.
    radius : int
        The distance searched (0: no fields).

    Examples
    --------
    >>> format_size(window_fields_memory((1024, 1024), 100_000, 60))
    '2.7 GiB'
    >>> window_fields_memory((1024, 1024), 100_000, 0)
    0

    In 3-D every axis counts (10,000 drones in 64^3, radius 10: a cube of 21^3 each):

    >>> window_fields_memory((64, 64, 64), 10_000, 10) == 2 * 10_000 * 21**3
    True
    """
    r = int(radius)
    if r <= 0:
        return 0
    cells = 1
    for v in shape:  # every axis of the window (2-D: a square, 3-D: a cube)
        cells *= min(2 * r + 1, int(v))
    item = 1 if r < 255 else 2 if r < 65535 else 4
    return 2 * int(n_agents) * cells * item


def simulation_memory(
    world_shape: tuple[int, ...], grid_shape: tuple[int, ...], n_agents: int
) -> int:
    """Estimated peak bytes of a world run (:func:`gridform.world.simulate`).

    The route is a BFS over the world's cells; each obstacle step plans a
    transition on the formation grid with obstacles.

    Parameters
    ----------
    world_shape, grid_shape : tuple of int
        The world's and the formation grid's shapes (2-D, or 3-D voxels).
    n_agents : int
        The agents of the formation.

    Examples
    --------
    >>> format_size(simulation_memory((20000, 20000), (11, 11), 5))
    '35.8 GiB'
    """
    world = math.prod(int(v) for v in world_shape) * BYTES_PER_CELL_BFS
    return world + transition_memory(grid_shape, n_agents, bfs=True)


def check_memory(need: float, max_memory: Any = None, *, what: str) -> None:
    """Raise :class:`~gridform.exceptions.ResourceLimitError` if ``need`` bytes exceed the limit.

    ``max_memory``: bytes, ``math.inf``, a size string, or ``None`` for the limit in
    force (:func:`default_max_memory`). ``what`` names the job in the message.

    Parameters
    ----------
    need : float
        Estimated bytes of the job.
    max_memory : float, int, str or None
        The limit (see above).
    what : str
        The job, for the message.
    """
    limit = resolve_max_memory(max_memory)
    if need > limit:
        raise ResourceLimitError(
            f"{what} needs about {format_size(need)}, over the memory limit of "
            f"{format_size(limit)}; raise it with max_memory= (command line: "
            "--max-memory SIZE, e.g. 64G or none)"
        )


@dataclass(frozen=True)
class Deadline:
    """The end of a time limit on the ``time.perf_counter`` clock (``None``: no limit).

    Parameters
    ----------
    end : float or None
        The ``time.perf_counter()`` value at which the limit is reached.

    >>> d = Deadline.after(None)
    >>> d.expired(), d.left() is None
    (False, True)
    >>> Deadline.after(1e-9).expired()
    True
    """

    end: float | None

    @classmethod
    def after(cls, seconds: float | None) -> Deadline:
        """The deadline ``seconds`` from now.

        Parameters
        ----------
        seconds : float or None
            None: no limit.
        """
        return cls(None if seconds is None else time.perf_counter() + seconds)

    def expired(self) -> bool:
        return self.end is not None and time.perf_counter() >= self.end

    def left(self) -> float | None:
        """Seconds left (``>= 0``), or ``None`` without a limit."""
        return None if self.end is None else max(0.0, self.end - time.perf_counter())


_deadline: ContextVar[Deadline | None] = ContextVar("gridform_deadline", default=None)


@contextlib.contextmanager
def deadline_in_force(deadline: Deadline) -> Iterator[None]:
    """Make ``deadline`` the one :func:`check_time` checks inside the block.

    Parameters
    ----------
    deadline : Deadline
        The deadline (``Deadline(None)``: no limit).

    Examples
    --------
    >>> with deadline_in_force(Deadline.after(1e-9)):
    ...     check_time(1.0, what="a test")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridform.exceptions.TimeLimitError: a test would take about 1 s, more than the 0 s left ...
    >>> check_time(1e9, what="outside any deadline")
    """
    token = _deadline.set(deadline)
    try:
        yield
    finally:
        _deadline.reset(token)


def check_time(seconds: float, *, what: str) -> None:
    """Refuse a step that cannot be interrupted and would overrun the deadline in force.

    Raises :class:`~gridform.exceptions.TimeLimitError` (exit 4 on the command line)
    when ``seconds``, the step's estimated time, exceed the time left of the
    deadline set by :func:`deadline_in_force`; nothing without one, nor for a step
    estimated under :data:`UNINTERRUPTIBLE_FLOOR_SECONDS`.

    Parameters
    ----------
    seconds : float
        The step's estimated time.
    what : str
        The step, for the message.
    """
    deadline = _deadline.get()
    left = None if deadline is None else deadline.left()
    if left is not None and seconds > max(left, UNINTERRUPTIBLE_FLOOR_SECONDS):
        raise TimeLimitError(
            f"{what} would take about {seconds:.3g} s, more than the {left:.3g} s left of "
            "the time limit, and cannot be interrupted; raise time_limit= (command line: "
            "--time-limit S)"
        )


def deadline_now() -> Deadline | None:
    """The deadline in force (:func:`deadline_in_force`), or None.

    Read it in the calling thread: worker threads do not see the caller's
    context, so a loop that runs on threads takes it as an argument of
    :func:`check_expired`.

    Returns
    -------
    Deadline or None
    """
    return _deadline.get()


def check_expired(deadline: Deadline | None, *, what: str) -> None:
    """Stop a long step whose deadline has passed: :class:`~gridform.exceptions.TimeLimitError`.

    The searches and the sparse assignment call it between their chunks, so a
    time limit holds inside the first pass of a large plan too (before it there is
    no complete plan to return; re-plans catch the error and keep the plan so far).

    Parameters
    ----------
    deadline : Deadline or None
        The deadline (:func:`deadline_now`); None: no limit.
    what : str
        The step, for the message.

    Examples
    --------
    >>> check_expired(Deadline(None), what="a test")
    >>> check_expired(Deadline.after(0.0), what="the searches")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridform.exceptions.TimeLimitError: the time limit passed during the searches, ...
    """
    if deadline is not None and deadline.expired():
        raise TimeLimitError(
            f"the time limit passed during {what}, before a complete plan existed; "
            "raise time_limit= (command line: --time-limit S)"
        )
