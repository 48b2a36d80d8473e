"""Re-planning after robot failures: where a failed robot may stand, which target is dropped.

Design. The decentralized executor (:mod:`.decentralized`) halts the robots when
a heartbeat goes missing; every robot that is not suspected reports a
:class:`Report` to the re-plan's leader, which turns them into a
:class:`Decision` with :func:`decide` (a pure function: every robot given the
same reports computes the same decision and, planning being deterministic, the
same plan and plan hash).

**Where a failed robot may stand.** A suspect cannot report; its cell is bounded
from the others' reports. Its progress (moves done) in the latest plan is at
least the largest progress any live robot heard from it, and at most what the
plan's precedence allows given the live robots' final progress: its next move
cannot start before the previous user of that cell has *arrived* (a least fixed
point over the suspects, :func:`progress_bounds`); and at most the *lease* its
watcher granted (a robot starts a move only with its watcher's lease), when the
watcher reports; and at 0 when the decision's leader reports that it never said
*go*. Every cell between the two bounds is an
obstacle of the new plan. That also covers a robot suspected wrongly: it keeps
moving only until it hears it is excluded, and never past the bound.

**Which target is dropped.** The formation is the latest plan's target set. A
target on which a failed robot surely stands (its bound is that one cell) stays
in the formation, *filled* by that robot; targets on other cells a failed robot
may hold cannot be reached and are dropped. When more targets than live robots
remain, the ones dropped are those that the least-total-L1 assignment of the live
robots (``scipy.optimize.linear_sum_assignment`` on the rectangular cost, ties by
cell order) leaves unmatched: the kept set minimises
:func:`gridform.grid.formation_error`'s deviation from where the robots stand, so
the shape keeps every target the live robots can fill cheapest. When fewer remain
than there are live robots (a robot that stopped *during* a move is taken to block
both cells of the move, and in a dense formation both are targets), the missing
targets are made up by *substitute* cells (:func:`substitute_cells`), at most as
many as the target cells the failed robots may hold beyond one each (a failed
robot stands on one of its possible cells: only the uncertainty is made up, never
a target that is lost for another reason): free cells of a region a live robot
stands in, nearest (L1) to the targets that were lost, then nearest to the
formation, then in cell order. So the shape deviates only next to the hole the
failed robot left. When that is not enough (or the caller turned substitutes
off) the robots cannot finish, and the decision says why.

Examples
--------
>>> keep, filled, why = choose_targets([[0, 0], [0, 1], [0, 5]], [[0, 0]], [], [[0, 2]])
>>> keep.tolist(), filled.tolist(), why
([[0, 1]], [[0, 0]], None)
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._scipy_lsa import linear_sum_assignment
from .._typing import Cells
from .precedence import Precedence

__all__ = [
    "Decision",
    "Report",
    "back_token",
    "choose_targets",
    "decide",
    "incarnations",
    "out_robots",
    "out_token",
    "plan_hash",
    "possible_cells",
    "progress_bounds",
    "substitute_cells",
]

State = tuple[int, frozenset[int]]


@dataclass(frozen=True, eq=False)
class Decision:
    """What the robots execute: the original plan (epoch 0) or a re-plan.

    Attributes
    ----------
    epoch : int
        The barrier it ends (0: the original plan).
    excluded : frozenset of int
        Every robot taken out so far (failed, or suspected: both are obstacles), as
        tokens that also record robots that came back (:func:`out_token`).
    robots : tuple of int
        The live robots, the plan's agent order.
    start : (n, 2) int array
        Their cells when the plan starts.
    targets : (n, 2) int array
        The target cells they go to (a set).
    filled : (k, 2) int array
        Targets held by failed robots (part of the formation reached).
    dead_cells : (d, 2) int array
        Every cell a failed robot may stand on (obstacles of the plan).
    leader : int
        The robot that decided (-1 for the original plan).
    plan_hash : str
        The hash of the plan (:func:`plan_hash`); every robot checks its own.
    reason : str or None
        Why the robots cannot finish (then there is no plan).
    formation : (F, 2) int array
        The original formation (one cell per robot of the original plan): every
        decision chooses its targets from it again, so a robot back brings back
        the targets its failure had dropped.
    dead_of : tuple of (int, (m, 2) int array)
        Per robot out, the cells it may hold.
    """

    epoch: int
    excluded: frozenset[int]
    robots: tuple[int, ...]
    start: Cells
    targets: Cells
    filled: Cells
    dead_cells: Cells
    leader: int = -1
    plan_hash: str = ""
    reason: str | None = None
    formation: Cells = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    dead_of: tuple[tuple[int, Cells], ...] = ()

    @property
    def state(self) -> State:
        """``(epoch, excluded)``, the barrier state this decision ends."""
        return (self.epoch, self.excluded)


@dataclass(frozen=True)
class Report:
    """What a halted robot tells the re-plan's leader.

    Attributes
    ----------
    cell : (int, int)
        Where it stands.
    decision : Decision
        The latest decision it received (started or not).
    executing : bool
        Whether it started executing it.
    progress : int
        Moves it made in that decision's plan (0 when not executing).
    heard : mapping of int to int
        The largest progress it heard of other robots in that plan.
    granted : mapping of int to int
        The progress it allowed the robot it watches (a robot starts a move only
        with its watcher's lease, so this bounds that robot's progress).
    """

    cell: tuple[int, int]
    decision: Decision
    executing: bool
    progress: int
    heard: Mapping[int, int]
    granted: Mapping[int, int] = field(default_factory=dict)


def plan_hash(prec: Precedence) -> str:
    """A short hash of a plan's moves (start cells, moves, precedence).

    Parameters
    ----------
    prec : Precedence
        The plan's precedence.

    Examples
    --------
    >>> from gridform.execution import precedence_from_trajectory
    >>> len(plan_hash(precedence_from_trajectory([[[0, 0]], [[0, 1]]])))
    16
    """
    h = hashlib.sha256()
    for a in (prec.start, prec.agent, prec.src, prec.dst, prec.after):
        h.update(np.ascontiguousarray(a, dtype=np.int64).tobytes())
    return h.hexdigest()[:16]


def progress_bounds(
    prec: Precedence, final: Mapping[int, int], lower: Mapping[int, int]
) -> dict[int, int]:
    """The most moves each suspect agent can have made, given the others' final progress.

    Parameters
    ----------
    prec : Precedence
        The plan.
    final : mapping of agent to int
        The progress of every agent that reported (final: it is halted).
    lower : mapping of agent to int
        The suspects (keys) and the least progress known of each.

    Returns
    -------
    dict of agent to int

    Examples
    --------
    Agent 1 follows agent 0 along a row; agent 0 is halted before moving, so agent 1
    (a suspect) cannot have moved:

    >>> from gridform.execution import precedence_from_trajectory
    >>> p = precedence_from_trajectory([[[0, 1], [0, 0]], [[0, 2], [0, 1]]], following=True)
    >>> progress_bounds(p, {0: 0}, {1: 0}), progress_bounds(p, {0: 1}, {1: 0})
    ({1: 0}, {1: 1})
    """
    off, after, agent = prec.move_offset, prec.after, prec.agent
    prog = {**dict(final), **dict(lower)}
    changed = True
    while changed:
        changed = False
        for x in lower:
            while prog[x] < off[x + 1] - off[x]:
                p = int(after[off[x] + prog[x]])
                if p >= 0 and prog.get(int(agent[p]), 0) <= p - int(off[agent[p]]):
                    break
                prog[x] += 1
                changed = True
    return {x: prog[x] for x in lower}


def possible_cells(prec: Precedence, agent: int, low: int, high: int) -> Cells:
    """The cells agent ``agent`` holds after ``low`` to ``high`` of its moves, in order.

    Parameters
    ----------
    prec : Precedence
        The plan.
    agent : int
        The agent.
    low, high : int
        Least and most moves it can have made.

    Examples
    --------
    >>> from gridform.execution import precedence_from_trajectory
    >>> p = precedence_from_trajectory([[[0, 0]], [[0, 1]], [[0, 2]]])
    >>> possible_cells(p, 0, 0, 1).tolist(), possible_cells(p, 0, 2, 2).tolist()
    ([[0, 0], [0, 1]], [[0, 2]])
    """
    o = int(prec.move_offset[agent])
    first = prec.start[agent] if low == 0 else prec.dst[o + low - 1]
    return np.vstack([first[None, :], prec.dst[o + low : o + high]]).astype(np.int64)


def _cell_set(cells: Any) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in np.asarray(cells, dtype=np.int64).reshape(-1, 2)}


def _cells(cells: Sequence[tuple[int, int]] | set[tuple[int, int]]) -> Cells:
    return np.array(sorted(cells), dtype=np.int64).reshape(-1, 2)


def _blocked_grid(grid: Any, cells: set[tuple[int, int]]) -> NDArray[np.bool_]:
    g = np.array(grid, dtype=bool)
    for c in cells:
        g[c] = True
    return g


def _reachable(blocked: NDArray[np.bool_], alive: Any) -> Cells:
    """The free cells of the 4-connected regions that hold a live robot."""
    from scipy.ndimage import label  # lazy: scipy's start-up only when robots failed

    regions, _ = label(~blocked)
    pos = np.asarray(alive, dtype=np.int64).reshape(-1, 2)
    mine = np.unique(regions[pos[:, 0], pos[:, 1]])
    return np.argwhere(np.isin(regions, mine[mine > 0])).astype(np.int64)


def substitute_cells(grid: Any, taken: Any, lost: Any, alive: Any, k: int) -> Cells:
    """``k`` free cells that replace targets no live robot can reach (nearest to those first).

    Parameters
    ----------
    grid : (R, C) bool array
        Cells no robot may enter (the grid's obstacles and every cell a failed robot
        may hold).
    taken : (t, 2) cells
        Cells already in the formation (never chosen).
    lost : (l, 2) cells
        The targets that cannot be reached (the substitutes go next to them).
    alive : (n, 2) cells
        Where the live robots stand: a substitute lies in a 4-connected free region
        that holds a live robot.
    k : int
        How many.

    Returns
    -------
    (m, 2) int array
        ``m <= k`` cells, by least L1 distance to a lost target, then to the nearest
        formation cell, then by cell (row, column) order.

    Examples
    --------
    >>> grid = np.zeros((1, 6), dtype=bool)
    >>> grid[0, 2] = True  # a failed robot may stand there
    >>> substitute_cells(grid, [[0, 3]], [[0, 2]], [[0, 0], [0, 5]], 1).tolist()
    [[0, 1]]
    """
    pos = np.asarray(alive, dtype=np.int64).reshape(-1, 2)
    ok = np.zeros(np.shape(grid), dtype=bool)
    reach = _reachable(np.asarray(grid, dtype=bool), pos)
    ok[reach[:, 0], reach[:, 1]] = True
    tk = np.asarray(taken, dtype=np.int64).reshape(-1, 2)
    ok[tk[:, 0], tk[:, 1]] = False
    cand = np.argwhere(ok).astype(np.int64)
    if not len(cand) or k <= 0:
        return np.zeros((0, 2), dtype=np.int64)
    ref = [np.asarray(c, dtype=np.int64).reshape(-1, 2) for c in (lost, taken)]
    keys = [
        np.abs(cand[:, None, :] - r[None, :, :]).sum(axis=2).min(axis=1)
        if len(r)
        else np.zeros(len(cand), dtype=np.int64)
        for r in ref
    ]
    order = np.lexsort((cand[:, 1], cand[:, 0], keys[1], keys[0]))
    return cand[order[:k]]


def choose_targets(
    formation: Any, filled: Any, dead: Any, alive: Any, grid: Any = None, spare: int = 0
) -> tuple[Cells, Cells, str | None]:
    """The targets the live robots go to after failures (the rule: module docstring).

    Parameters
    ----------
    formation : (F, 2) cells
        The formation (every target, filled ones included).
    filled : (k, 2) cells
        Targets failed robots surely hold.
    dead : (d, 2) cells
        Every other cell a failed robot may hold.
    alive : (n, 2) cells
        Where the live robots stand.
    grid : (R, C) bool array, optional
        The grid's obstacles. Given, up to ``spare`` missing targets are made up by
        :func:`substitute_cells`; not given, too few targets are a reason to stop.
    spare : int
        How many targets may be substituted: the target cells the failed robots
        may hold beyond one each (the uncertainty of where a robot stopped during
        a move; its real cell is one of them).

    Returns
    -------
    targets, filled : (n, 2) and (k, 2) int arrays
    reason : str or None
        Why there are too few targets, when there are.
    """
    form, full, blocked = _cell_set(formation), _cell_set(filled), _cell_set(dead)
    free = sorted(form - full - blocked)
    pos = np.asarray(alive, dtype=np.int64).reshape(-1, 2)
    g = None if grid is None else _blocked_grid(grid, full | blocked)
    if g is not None and len(pos):
        free = [c for c in free if c in _cell_set(_reachable(g, pos))]
    if len(free) < len(pos) and g is not None and spare > 0:
        lost = _cells(form - set(free) - full)
        extra = substitute_cells(g, _cells(form), lost, pos, min(spare, len(pos) - len(free)))
        free = sorted(set(free) | _cell_set(extra))
    if len(free) < len(pos):
        return (
            _cells(free),
            _cells(full),
            f"{len(pos)} live robots but only {len(free)} reachable target cells "
            f"({len(form & blocked)} target cells may be held by failed robots)",
        )
    if len(free) > len(pos) and len(pos):
        cand = np.array(free, dtype=np.int64)
        cost = np.abs(pos[:, None, :] - cand[None, :, :]).sum(axis=2)
        _, cols = linear_sum_assignment(cost)
        free = sorted(map(tuple, cand[np.sort(cols)].tolist()))
    elif not len(pos):
        free = []
    return _cells(free), _cells(full), None


def decide(
    epoch: int,
    suspects: frozenset[int],
    reports: Mapping[int, Report],
    leader: int,
    precedence_of: Any,
    substitute: bool = True,
) -> Decision:
    """The re-plan's decision from the live robots' reports (without its plan hash).

    Parameters
    ----------
    epoch : int
        The barrier's epoch.
    suspects : frozenset of int
        Every robot excluded (earlier ones included).
    reports : mapping of robot to Report
        One report per robot not in ``suspects``.
    leader : int
        The deciding robot.
    precedence_of : callable
        ``Decision -> Precedence``, the plan of a decision.
    substitute : bool
        Replace unreachable targets by free cells when too few remain
        (:func:`substitute_cells`); ``False``: stop with a reason instead.

    Returns
    -------
    Decision
        ``reason`` set when the robots cannot finish.
    """
    latest = max((r.decision for r in reports.values()), key=lambda d: d.epoch)
    empty = np.zeros((0, 2), dtype=np.int64)
    if 2 * len(reports) <= len(latest.robots):
        why = f"no majority: {len(reports)} of {len(latest.robots)} robots reported"
        return Decision(
            epoch, suspects, tuple(sorted(reports)), empty, empty, empty, empty, leader, "", why
        )
    prec = precedence_of(latest)
    formation = latest.formation
    out = set(out_robots(suspects, len(formation)))
    groups = {x: c for x, c in latest.dead_of if x in out}  # a robot back frees its cells
    groups.update(_new_failures(latest, reports, [r for r in latest.robots if r in out], prec))
    form = _cell_set(formation)
    filled, dead, spare = [empty], [empty], 0
    for x in sorted(groups):
        cells = groups[x]
        if len(cells) == 1 and (int(cells[0, 0]), int(cells[0, 1])) in form:
            filled.append(cells)
        else:
            dead.append(cells)
            spare += max(0, len(_cell_set(cells) & form) - 1)
    alive = tuple(sorted(reports))
    start = np.array([reports[r].cell for r in alive], dtype=np.int64).reshape(-1, 2)
    dead_cells = _cells(_cell_set(np.vstack(dead)) | _cell_set(np.vstack(filled)))
    grid = None
    if prec.shape is not None and substitute:
        grid = np.zeros(prec.shape, dtype=bool) if prec.obstacles is None else prec.obstacles
    targets, full, reason = choose_targets(
        formation, np.vstack(filled), np.vstack(dead), start, grid, spare
    )
    return Decision(
        epoch,
        suspects,
        alive,
        start,
        targets,
        full,
        dead_cells,
        leader,
        "",
        reason,
        formation,
        tuple(sorted(groups.items())),
    )


def _new_failures(
    latest: Decision, reports: Mapping[int, Report], new: list[int], prec: Precedence
) -> dict[int, Cells]:
    """The cells each robot out of ``latest``'s plan may hold (module docstring)."""
    index = {r: a for a, r in enumerate(latest.robots)}
    final = {
        index[r]: (rep.progress if rep.executing and rep.decision is latest else 0)
        for r, rep in reports.items()
        if r in index
    }
    lower = {index[x]: 0 for x in new}
    news = set(new)
    current = [rep for rep in reports.values() if rep.executing and rep.decision is latest]
    for rep in current:
        for x, p in rep.heard.items():
            if x in news:
                lower[index[x]] = max(lower[index[x]], int(p))
    high = progress_bounds(prec, final, lower)
    lead = reports.get(latest.leader)
    if lead is not None and lead.decision is latest and not lead.executing:
        high = {a: 0 for a in lower}  # its leader never said go: nobody moved on it
    for rep in current:
        for x, p in rep.granted.items():
            if x in news:
                a = index[x]
                high[a] = max(lower[a], min(high[a], int(p)))
    return {x: possible_cells(prec, index[x], lower[index[x]], high[index[x]]) for x in new}


def out_token(robot: int, incarnation: int, n: int) -> int:
    """The token of an excluded set that takes ``robot``'s ``incarnation`` out.

    Design. A barrier state's excluded set only grows (it is merged by union), yet
    a robot that comes back must be live again. So the set holds *tokens*:
    ``robot + 2 k n`` takes incarnation ``k`` of the robot out, ``robot + (2 k - 1) n``
    says it came back as incarnation ``k >= 1``. A robot's incarnation is the
    largest it came back as (0 if never) and it is out iff that incarnation's out
    token is in the set. Without recoveries the tokens are the robot ids.

    Parameters
    ----------
    robot, incarnation, n : int
        The robot, its incarnation and the number of robots.

    Examples
    --------
    >>> ex = frozenset({out_token(2, 0, 5), back_token(2, 1, 5)})
    >>> sorted(ex), out_robots(ex, 5), out_robots(ex | {out_token(2, 1, 5)}, 5)
    ([2, 7], [], [2])
    """
    return robot + 2 * incarnation * n


def back_token(robot: int, incarnation: int, n: int) -> int:
    """The token saying ``robot`` came back as ``incarnation`` (>= 1): see :func:`out_token`.

    Parameters
    ----------
    robot, incarnation, n : int
        The robot, its new incarnation and the number of robots.
    """
    return robot + (2 * incarnation - 1) * n


def incarnations(excluded: frozenset[int], n: int) -> dict[int, int]:
    """Every robot's incarnation in an excluded set (robots never back: absent).

    Parameters
    ----------
    excluded : frozenset of int
        Tokens (:func:`out_token`).
    n : int
        The number of robots.
    """
    inc: dict[int, int] = {}
    for t in excluded:
        r, q = t % n, t // n
        if q % 2:
            inc[r] = max(inc.get(r, 0), (q + 1) // 2)
    return inc


def out_robots(excluded: frozenset[int], n: int) -> list[int]:
    """The robots an excluded set takes out now, sorted (see :func:`out_token`).

    Parameters
    ----------
    excluded : frozenset of int
        Tokens.
    n : int
        The number of robots.
    """
    inc = incarnations(excluded, n)
    return sorted({t % n for t in excluded if t == out_token(t % n, inc.get(t % n, 0), n)})


def original_decision(prec: Precedence) -> Decision:
    """The original plan as the decision of epoch 0.

    Parameters
    ----------
    prec : Precedence
        The plan.
    """
    empty = np.zeros((0, 2), dtype=np.int64)
    return Decision(
        0,
        frozenset(),
        tuple(range(prec.n_agents)),
        prec.start.copy(),
        prec.targets,
        empty,
        empty,
        -1,
        plan_hash(prec),
        None,
        prec.targets,
    )


def dead_obstacles(decision: Decision, shape: tuple[int, int], base: Any) -> NDArray[np.bool_]:
    """The obstacle grid of a re-plan: the grid's own plus every cell a failed robot may hold.

    Parameters
    ----------
    decision : Decision
        The re-plan's decision.
    shape : (int, int)
        The grid.
    base : (R, C) bool array or None
        The grid's obstacles.
    """
    grid = np.zeros(shape, dtype=bool) if base is None else np.array(base, dtype=bool)
    d = decision.dead_cells
    grid[d[:, 0], d[:, 1]] = True
    return grid
