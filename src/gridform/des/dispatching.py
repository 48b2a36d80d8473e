"""Algorithm 1 (ControlMatrices): the p-invariant LBFS dispatching matrices.

For every resource (cell) ``j`` that more than one rule needs — a column of ``Fr``
with more than one non-zero — the rules that enter ``j`` share one *token*. Their
order is last-buffer-first-served as the paper states it: by the distance from
the rule to the last rule of its path, longest first (``d^x_u = max`` of the
rule's column of ``D_x``, lines 4–6), ties by rule index. The token starts at the
first rule of the order (line 7). ``dispatching="lbfs-arrival"`` (used by the ``safe``
transition policy) breaks ties of equal remaining distance by how soon each agent
reaches the cell along its path, so an agent already in front is not made to
wait for one behind it. ``dispatching="plan"`` takes the order from a plan made by
another method (``rule_time``: the step at which each rule fires in that plan),
so the model dispatches exactly the plan's order of agents through every shared
cell (:mod:`gridform.optimal` builds its plans' models so). When a rule fires,
the token passes to the next rule of the order, and from the last back to the
first (line 9: ``S_{d,j}`` is ``F_{d,j}^T`` with its last row moved to the top —
a p-invariant, one token per resource, so two agents never enter a shared cell at the same step).

One dispatch variable per (shared resource, rule) pair; variables are grouped by
resource (ascending) and, inside a group, in LBFS order. ``Fd`` is
rules x variables, ``Sd`` variables x rules.

Instead of forming ``D_x . F_{d,j}`` (a dense rules x rules product), the maximum
of each column is computed in closed form, ``d = (last rule of the path) - (rule)``;
:func:`rule_distance_matrix` builds ``D_x`` itself for small models, and a test
checks the two agree.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._checks import as_choice, as_real_array, short_repr
from ..exceptions import InvalidInputError
from ._pattern import BoolPattern

if TYPE_CHECKING:
    from scipy import sparse

__all__ = ["control_matrices", "lbfs_distances", "rule_distance_matrix"]


def rule_distance_matrix(path_lengths: list[int] | NDArray[np.int64]) -> NDArray[np.int64]:
    """The rule-distance matrix ``D_x`` (dense).

    ``Dx[i, j] = i - j`` if rules ``x_i`` and ``x_j`` are on the same path and
    ``i >= j``, else ``-1``.

    Parameters
    ----------
    path_lengths : list or ndarray of int
        ``|P_n|`` of every agent's path.

    Examples
    --------
    >>> rule_distance_matrix([3, 2]).tolist()
    [[0, -1, -1], [1, 0, -1], [-1, -1, 0]]
    """
    lengths = np.asarray(path_lengths, dtype=np.int64)
    agent = np.repeat(np.arange(len(lengths)), lengths - 1)
    idx = np.arange(len(agent))
    diff = idx[:, None] - idx[None, :]
    same = agent[:, None] == agent[None, :]
    return np.where(same & (diff >= 0), diff, -1).astype(np.int64)


def lbfs_distances(path_lengths: NDArray[np.int64]) -> NDArray[np.int64]:
    """``d^x_u`` of every rule: the number of rules after it on its own path.

    Equal to the column maxima of ``D_x`` (lines 4–6 of Algorithm 1).

    Parameters
    ----------
    path_lengths : ndarray of int
        ``|P_n|`` of every agent's path.

    Examples
    --------
    >>> lbfs_distances(np.array([3, 2])).tolist()
    [1, 0, 0]
    """
    lengths = np.asarray(path_lengths, dtype=np.int64)
    n_rules = lengths - 1
    last = np.cumsum(n_rules) - 1
    agent = np.repeat(np.arange(len(lengths)), n_rules)
    return (last[agent] - np.arange(int(n_rules.sum()))).astype(np.int64)


def control_matrices(
    Fr: sparse.spmatrix,
    path_lengths: NDArray[np.int64],
    *,
    dispatching: str = "lbfs",
    rule_time: NDArray[np.int64] | None = None,
) -> tuple[
    sparse.csr_matrix,
    sparse.csr_matrix,
    NDArray[np.bool_],
    NDArray[np.int64],
    NDArray[np.int64],
]:
    """Algorithm 1: ``Fd``, ``Sd`` and ``u_d(0)`` from ``Fr`` and the path lengths.

    Parameters
    ----------
    Fr : scipy.sparse matrix
        The resource-requirements matrix Fr (rules x resources).
    path_lengths : ndarray of int
        ``|P_n|`` of every agent's path.
    dispatching : {'lbfs', 'lbfs-arrival', 'plan'}
        The dispatching rule (see :func:`gridform.des.build_model`).
    rule_time : ndarray of int, optional
        With ``dispatching="plan"``: the step at which each rule fires in the plan.

    Returns
    -------
    Fd : csr_matrix, bool, rules x variables
    Sd : csr_matrix, bool, variables x rules
    ud0 : ndarray of bool
    dispatch_resource, dispatch_rule : ndarray of int
        Resource and rule of each dispatch variable.

    Raises
    ------
    InvalidInputError
        An unknown ``dispatching``; ``rule_time`` without ``dispatching="plan"`` (or the
        other way round) or not one integer per rule; ``Fr`` not a 2-D matrix;
        ``path_lengths`` not integers ``>= 1`` whose rules (``sum |P_n| - 1``)
        are the rows of ``Fr``.

    Examples
    --------
    Two rules need resource 0; the rule with the longer remaining path (rule 0)
    gets the token first:

    >>> from scipy import sparse
    >>> Fr = sparse.csr_matrix(np.array([[1, 0], [0, 1], [1, 0]], dtype=bool))
    >>> Fd, Sd, ud0, res, rule = control_matrices(Fr, np.array([3, 2]))
    >>> Fd.toarray().astype(int).tolist(), Sd.toarray().astype(int).tolist()
    ([[1, 0], [0, 0], [0, 1]], [[0, 0, 1], [1, 0, 0]])
    >>> ud0.astype(int).tolist()
    [1, 0]
    >>> control_matrices(Fr, np.array([3, 3]))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: path_lengths [3, 3] give 4 rules ..., Fr has 3 rows
    """
    Fr, path_lengths, rule_time = _check_arguments(Fr, path_lengths, dispatching, rule_time)
    n_rules, n_res = Fr.shape
    res_of_nz = np.repeat(np.arange(n_res, dtype=np.int64), np.diff(Fr.indptr))
    res, rule, nxt = dispatch_order(
        res_of_nz,
        Fr.indices.astype(np.int64),
        path_lengths,
        dispatching=dispatching,
        rule_time=rule_time,
    )
    Fd, Sd = _dispatch_patterns(rule, nxt, n_rules)
    return Fd.tocsr(), Sd.tocsr(), group_starts(res), res, rule


def dispatch_order(
    pair_resource: NDArray[np.int64],
    pair_rule: NDArray[np.int64],
    path_lengths: NDArray[np.int64],
    *,
    dispatching: str,
    rule_time: NDArray[np.int64] | None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The kernel of Algorithm 1 on the ones of ``Fr``, given as (resource, rule) pairs.

    Returns the dispatch variables' resources and rules, grouped by resource
    (ascending) and in the dispatching's order inside a group, and the variable each
    passes the token to (the next of its group, the last to the first: ``Sd``).
    The arguments are trusted (checked by :func:`control_matrices` or
    :func:`~gridform.des.build_model`); the order does not depend on the order of
    the pairs (the rule is the last sort key).

    Parameters
    ----------
    pair_resource, pair_rule : ndarray of int
        The column (resource) and row (rule) of each one of ``Fr``.
    path_lengths : ndarray of int
        ``|P_n|`` of every agent's path.
    dispatching : {'lbfs', 'lbfs-arrival', 'plan'}
        The dispatching rule.
    rule_time : ndarray of int or None
        With ``dispatching="plan"``: the step at which each rule fires in the plan.

    Examples
    --------
    Rules 0 and 2 need resource 0 (as in :func:`control_matrices`):

    >>> res, rule, nxt = dispatch_order(np.array([0, 1, 0]), np.array([0, 1, 2]),
    ...                                 np.array([3, 2]), dispatching="lbfs", rule_time=None)
    >>> res.tolist(), rule.tolist(), nxt.tolist()
    ([0, 0], [0, 2], [1, 0])
    """
    n_res = int(pair_resource.max()) + 1 if len(pair_resource) else 0
    shared = np.bincount(pair_resource, minlength=n_res)[pair_resource] > 1
    res = pair_resource[shared].astype(np.int64)
    rule = pair_rule[shared].astype(np.int64)
    d = lbfs_distances(np.asarray(path_lengths, dtype=np.int64))[rule] if len(rule) else rule
    if dispatching == "plan":
        order = np.lexsort((rule, np.asarray(rule_time)[rule], res))
    elif dispatching == "lbfs-arrival":
        # ties broken by how soon the agent reaches the cell along its path
        lengths = np.asarray(path_lengths, dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(lengths - 1)[:-1]])
        agent = np.repeat(np.arange(len(lengths)), lengths - 1)
        arrival = np.arange(int((lengths - 1).sum())) - offsets[agent] + 1
        order = np.lexsort((rule, arrival[rule], -d, res))
    else:
        order = np.lexsort((rule, -d, res))  # by resource, longest remaining, rule
    res, rule = res[order], rule[order]
    var = np.arange(len(rule), dtype=np.int64)
    first = group_starts(res)
    # next variable in the same group, cyclic
    group_start = np.maximum.accumulate(np.where(first, var, 0))
    last = np.ones(len(rule), dtype=bool)
    last[:-1] = res[:-1] != res[1:]
    return res, rule, np.where(last, group_start, var + 1).astype(np.int64)


def group_starts(res: NDArray[np.int64]) -> NDArray[np.bool_]:
    """``u_d(0)``: the first dispatch variable of each resource's group holds the token.

    Parameters
    ----------
    res : ndarray of int
        The resource of each dispatch variable, grouped (as ``dispatch_order``).
    """
    first = np.ones(len(res), dtype=bool)
    first[1:] = res[1:] != res[:-1]
    return first


def _dispatch_patterns(
    rule: NDArray[np.int64], nxt: NDArray[np.int64], n_rules: int
) -> tuple[BoolPattern, BoolPattern]:
    """``Fd`` (rules x variables) and ``Sd`` (variables x rules) as their ones.

    Parameters
    ----------
    rule, nxt : ndarray of int
        The rule of each dispatch variable and the variable it passes the token
        to, from ``dispatch_order``.
    n_rules : int
        The number of rules of the model.
    """
    var = np.arange(len(rule), dtype=np.int64)
    Fd = BoolPattern(rule, var, (n_rules, len(rule)))
    Sd = BoolPattern(nxt, rule, (len(rule), n_rules))
    return Fd, Sd


def _check_arguments(
    Fr: Any, path_lengths: Any, dispatching: Any, rule_time: Any
) -> tuple[sparse.csc_matrix, NDArray[np.int64], NDArray[np.int64] | None]:
    """The arguments of :func:`control_matrices`, checked: ``Fr`` as CSC, the
    lengths and the rule times as int64 arrays."""
    from scipy import sparse

    check_dispatching(dispatching, rule_time)
    try:
        csc = sparse.csc_matrix(Fr)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"Fr must be a 2-D (rules x resources) matrix, got {short_repr(Fr)}"
        ) from None
    lengths = _as_int_vector(path_lengths, "path_lengths", minimum=1)
    n_rules = int((lengths - 1).sum())
    if n_rules != csc.shape[0]:
        raise InvalidInputError(
            f"path_lengths {short_repr(lengths.tolist())} give {n_rules} rules (sum of |P_n| - 1), "
            f"Fr has {csc.shape[0]} rows"
        )
    return csc, lengths, check_rule_time(rule_time, n_rules)


def check_dispatching(dispatching: Any, rule_time: Any) -> None:
    """Refuse an unknown ``dispatching``, and ``rule_time`` without ``dispatching="plan"`` or
    the other way round (:class:`~gridform.exceptions.InvalidInputError`).

    Parameters
    ----------
    dispatching : str
        The dispatching rule.
    rule_time : array_like or None
        The plan's step of each rule.
    """
    as_choice(dispatching, "dispatching", ("lbfs", "lbfs-arrival", "plan"))
    if (dispatching == "plan") != (rule_time is not None):
        given = "None" if rule_time is None else "an array"
        raise InvalidInputError(
            "rule_time must be given with dispatching='plan' and only then, "
            f"got dispatching={dispatching!r} "
            f"and rule_time {given}"
        )


def check_rule_time(rule_time: Any, n_rules: int) -> NDArray[np.int64] | None:
    """``rule_time`` as int64, one integer per rule (``None`` stays ``None``).

    Parameters
    ----------
    rule_time : array_like or None
        The plan's step of each rule.
    n_rules : int
        The number of rules of the model.
    """
    if rule_time is None:
        return None
    times = _as_int_vector(rule_time, "rule_time", minimum=None)
    if len(times) != n_rules:
        raise InvalidInputError(
            f"rule_time must hold one step per rule ({n_rules}), got {len(times)}"
        )
    return times


def _as_int_vector(value: Any, name: str, *, minimum: int | None) -> NDArray[np.int64]:
    arr = as_real_array(value, name)
    if arr.ndim != 1 or arr.dtype.kind not in "iu":
        raise InvalidInputError(f"{name} must be a 1-D array of integers, got {short_repr(value)}")
    if minimum is not None and (arr < minimum).any():
        k = int(np.flatnonzero(arr < minimum)[0])
        raise InvalidInputError(f"{name}[{k}] must be >= {minimum}, got {arr[k]}")
    return arr.astype(np.int64, copy=False)
