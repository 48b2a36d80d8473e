"""The matrix model of a formation transition (Section III-B, after Bogdan et al. [13]).

Jobs, resources and rules are numbered as follows (all zero-based):

* **jobs** ``v^n_k`` — agent ``n`` occupying the k-th cell of its path. Agent 0's jobs
  come first, then agent 1's, ...; ``job_offset[n]`` is the index of ``v^n_0``.
* **resources** ``r_c`` — the distinct cells of all paths, sorted by
  ``(row, col)``; ``resource_cells[i]`` is the cell of resource ``i``.
* **rules** ``x^n_k`` (k = 1..|P_n|-1) — rule (2): "IF agent n is on p_n(k-1) AND
  p_n(k) is free AND u^d = 1 THEN move to p_n(k) and release p_n(k-1)". Agent
  0's rules come first; ``rule_offset[n]`` is the index of ``x^n_1``.

The four matrices, boolean and sparse (CSR):

* job-sequencing ``Fv`` (rules x jobs): ``Fv[x^n_k, v^n_{k-1}] = 1``;
* resource-requirements ``Fr`` (rules x resources): ``Fr[x^n_k, r(p_n(k))] = 1``;
* job-start ``Sv`` (jobs x rules): ``Sv[v^n_k, x^n_k] = 1``;
* resource-release ``Sr`` (resources x rules): ``Sr[r(p_n(k-1)), x^n_k] = 1``;

and ``F = [Fv Fr]``, ``S = [Sv; Sr]``. The state ``m = [v^c; r^c]``: ``v^c`` marks
the jobs in progress (cells occupied), ``r^c`` the idle resources. The
dispatching matrices ``Fd``, ``Sd`` and ``u_d(0)`` come from Algorithm 1
(:mod:`gridform.des.dispatching`).

Every matrix has ``O(total path length)`` non-zeros; nothing of size
rules x (jobs + resources) is ever stored densely.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy import sparse

from .._typing import Cells

__all__ = ["DESModel", "build_model"]


def _bool_csr(rows: NDArray[np.int64], cols: NDArray[np.int64], shape: tuple[int, int]):
    from scipy import sparse

    data = np.ones(len(rows), dtype=bool)
    return sparse.csr_matrix((data, (rows, cols)), shape=shape)


@dataclass(frozen=True, eq=False)
class DESModel:
    """The matrix discrete-event model of one formation transition.

    Attributes
    ----------
    paths : tuple of (L_n, 2) arrays
        The allocated paths; they define jobs, rules and resources.
    Fv, Fr, Sv, Sr : scipy.sparse.csr_matrix (bool)
        Job-sequencing, resource-requirements, job-start, resource-release.
    Fd, Sd : scipy.sparse.csr_matrix (bool)
        Dispatching matrix (rules x dispatch variables) and dispatching release
        matrix (dispatch variables x rules) of the p-invariant LBFS policy.
    ud0 : ndarray of bool
        Initial dispatching vector ``u_d(0)``.
    resource_cells : (n_resources, 2) array
        Cell of each resource.
    job_offset, rule_offset : arrays
        Index of each agent's first job / first rule.
    dispatch_resource : array
        Resource index of each dispatch variable.
    dispatch_rule : array
        Rule index of each dispatch variable (``Fd[dispatch_rule[c], c] = 1``).
    rule_job : ndarray of int
        Job index ``v^n_{k-1}`` each rule needs done (the non-zero of its row of Fv).
    rule_resource : ndarray of int
        Resource index each rule needs idle (its row of Fr).
    rule_release : ndarray of int
        Resource index each rule releases (its column of Sr).
    rule_agent : ndarray of int
        The agent of each rule.
    policy : {'lbfs', 'lbfs-arrival', 'plan'}
        The dispatching policy the model was built with (see :func:`build_model`).

    Examples
    --------
    >>> m = build_model([np.array([[0, 0], [0, 1]]), np.array([[1, 1]])])
    >>> m.n_jobs, m.n_rules, m.n_resources
    (3, 1, 3)
    >>> m.Fr.toarray().astype(int).tolist()
    [[0, 1, 0]]
    """

    paths: tuple[Cells, ...]
    Fv: sparse.csr_matrix
    Fr: sparse.csr_matrix
    Sv: sparse.csr_matrix
    Sr: sparse.csr_matrix
    Fd: sparse.csr_matrix
    Sd: sparse.csr_matrix
    ud0: NDArray[np.bool_]
    resource_cells: Cells
    job_offset: NDArray[np.int64]
    rule_offset: NDArray[np.int64]
    rule_job: NDArray[np.int64]
    rule_resource: NDArray[np.int64]
    rule_release: NDArray[np.int64]
    rule_agent: NDArray[np.int64]
    dispatch_resource: NDArray[np.int64]
    dispatch_rule: NDArray[np.int64]
    policy: str = "lbfs"
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def n_agents(self) -> int:
        return len(self.paths)

    @property
    def n_jobs(self) -> int:
        return int(self.Fv.shape[1])

    @property
    def n_rules(self) -> int:
        return int(self.Fv.shape[0])

    @property
    def n_resources(self) -> int:
        return int(self.Fr.shape[1])

    @property
    def F(self) -> sparse.csr_matrix:
        """Activity completion matrix ``F = [Fv Fr]``."""
        from scipy import sparse

        return sparse.hstack([self.Fv, self.Fr], format="csr")

    @property
    def S(self) -> sparse.csr_matrix:
        """Activity start matrix ``S = [Sv; Sr]``."""
        from scipy import sparse

        return sparse.vstack([self.Sv, self.Sr], format="csr")

    @property
    def Dx(self) -> NDArray[np.int64]:
        """The rule-distance matrix ``D_x`` (dense; for teaching and small models).

        ``Dx[i, j] = i - j`` (the number of rules from ``x_j`` to ``x_i``) when both
        rules are on the same path and ``i >= j``, else ``-1``.
        """
        from .dispatching import rule_distance_matrix

        return rule_distance_matrix([len(p) for p in self.paths])

    def initial_state(self) -> NDArray[np.int64]:
        """``m(0)``: each agent's first job in progress; resources idle unless occupied."""
        vc = np.zeros(self.n_jobs, dtype=np.int64)
        vc[self.job_offset] = 1
        rc = np.ones(self.n_resources, dtype=np.int64)
        rc[self.cell_resource(np.array([p[0] for p in self.paths]))] = 0
        return np.concatenate([vc, rc])

    def target_state(self) -> NDArray[np.int64]:
        """The state in which every agent has completed the last job of its path."""
        vc = np.zeros(self.n_jobs, dtype=np.int64)
        lengths = np.array([len(p) for p in self.paths], dtype=np.int64)
        vc[self.job_offset + lengths - 1] = 1
        rc = np.ones(self.n_resources, dtype=np.int64)
        rc[self.cell_resource(np.array([p[-1] for p in self.paths]))] = 0
        return np.concatenate([vc, rc])

    def cell_resource(self, cells: Cells) -> NDArray[np.int64]:
        """Resource index of each cell in ``cells`` (cells must be path cells).

        Parameters
        ----------
        cells : (K, 2) int array
            Cells ``(row, col)`` that lie on the model's paths.
        """
        key = self._cache.get("key")
        if key is None:
            key = self.resource_cells[:, 0] * (1 << 31) + self.resource_cells[:, 1]
            self._cache["key"] = key
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return np.searchsorted(key, c[:, 0] * (1 << 31) + c[:, 1]).astype(np.int64)

    def positions(self, m: NDArray[np.int64]) -> Cells:
        """Read the agents' cells from the state vector ``m`` (the paper: from ``v^c``).

        Parameters
        ----------
        m : ndarray of int
            A state vector ``m = [v^c; r^c]`` of the model (jobs first).
        """
        vc = np.asarray(m[: self.n_jobs]) > 0
        out = np.empty((self.n_agents, 2), dtype=np.int64)
        for n, p in enumerate(self.paths):
            lo = self.job_offset[n]
            k = int(np.flatnonzero(vc[lo : lo + len(p)])[0])
            out[n] = p[k]
        return out


def build_model(
    paths: list[Cells] | tuple[Cells, ...],
    *,
    policy: str = "lbfs",
    rule_time: NDArray[np.int64] | None = None,
) -> DESModel:
    """Build the matrix model ``Fv, Sv, Fr, Sr`` and, by Algorithm 1, ``Fd, Sd, u_d(0)``.

    Parameters
    ----------
    paths : list of (L_n, 2) int arrays
        One path per agent, first cell = current cell, last = target.
    policy : {'lbfs', 'lbfs-arrival', 'plan'}
        The dispatching policy: the paper's p-invariant LBFS, LBFS with ties
        broken by arrival order, or the order of a given plan (see
        :mod:`gridform.des.dispatching`).
    rule_time : (n_rules,) int array, optional
        ``policy="plan"`` only: the step at which each rule ``x^n_k`` fires in the
        plan (agent 0's rules first); the agents pass each shared cell in this order.

    Examples
    --------
    Two agents whose paths share the cell (0, 1):

    >>> m = build_model([np.array([[0, 0], [0, 1], [0, 2]]), np.array([[1, 1], [0, 1]])])
    >>> m.Fv.toarray().astype(int).tolist()
    [[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 0, 1, 0]]
    >>> m.ud0.astype(int).tolist()  # the token of (0, 1) goes first to agent 0's rule
    [1, 0]
    """
    from .dispatching import control_matrices

    paths = tuple(np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in paths)
    lengths = np.array([len(p) for p in paths], dtype=np.int64)
    n_jobs = int(lengths.sum())
    n_rules = int((lengths - 1).sum())
    job_offset = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    rule_offset = np.concatenate([[0], np.cumsum(lengths - 1)[:-1]]).astype(np.int64)
    allcells = np.concatenate(paths, axis=0)
    resource_cells = np.unique(allcells, axis=0).astype(np.int64)
    key = resource_cells[:, 0] * (1 << 31) + resource_cells[:, 1]
    res_of_job = np.searchsorted(key, allcells[:, 0] * (1 << 31) + allcells[:, 1])
    n_res = len(resource_cells)

    # rule x^n_k (k >= 1) <-> job v^n_k; build index arrays over all rules
    is_rule_job = np.ones(n_jobs, dtype=bool)
    is_rule_job[job_offset] = False
    entered_job = np.flatnonzero(is_rule_job).astype(np.int64)  # job started by each rule
    prev_job = entered_job - 1  # job that must be complete
    rule_agent = np.repeat(np.arange(len(paths)), lengths - 1).astype(np.int64)
    rules = np.arange(n_rules, dtype=np.int64)
    rule_resource = res_of_job[entered_job].astype(np.int64)
    rule_release = res_of_job[prev_job].astype(np.int64)

    Fv = _bool_csr(rules, prev_job, (n_rules, n_jobs))
    Fr = _bool_csr(rules, rule_resource, (n_rules, n_res))
    Sv = _bool_csr(entered_job, rules, (n_jobs, n_rules))
    Sr = _bool_csr(rule_release, rules, (n_res, n_rules))
    Fd, Sd, ud0, d_res, d_rule = control_matrices(Fr, lengths, policy=policy, rule_time=rule_time)
    return DESModel(
        paths=paths,
        Fv=Fv,
        Fr=Fr,
        Sv=Sv,
        Sr=Sr,
        Fd=Fd,
        Sd=Sd,
        ud0=ud0,
        resource_cells=resource_cells,
        job_offset=job_offset,
        rule_offset=rule_offset,
        rule_job=prev_job,
        rule_resource=rule_resource,
        rule_release=rule_release,
        rule_agent=rule_agent,
        dispatch_resource=d_res,
        dispatch_rule=d_rule,
        policy=policy,
    )
