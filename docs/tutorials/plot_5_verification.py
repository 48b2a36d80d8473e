"""
5. Verification campaigns
=========================

The paper's Theorem 1 says the method always completes a feasible transition; a
*campaign* tests such claims on many seeded random instances, each one planned,
checked by the independent validator and classified. Campaigns run in this
process, on local processes, or on a Dask cluster; the exhaustive check
enumerates every instance of a small grid.
"""

from gridform.verify import CampaignConfig, exhaustive_check, generate_instance, run_campaign

# %%
# One instance
# ------------
# Trial ``i`` of a campaign with seed ``s`` is always the same instance, so a
# failure can be replayed (``gridform transition FILE.json`` replays the
# instance files a campaign writes for its failures):

inst = generate_instance(3, 1, agents=(5, 10), obstacles=(0.1, 0.2))
print(inst.shape, len(inst.start), "agents,", int(inst.obstacles.sum()), "obstacle cells")

# %%
# The paper's policy against ``safe``, on local processes
# -------------------------------------------------------
# 100 random transitions with 5 to 15 agents and up to 20 % obstacles, on two
# worker processes. ``policy="paper"`` is the method exactly as written;
# ``"deadlock"`` counts its failures.

for policy in ("paper", "safe"):
    cfg = CampaignConfig(trials=100, agents=(5, 15), obstacles=(0.0, 0.2), policy=policy,
                         seed=1, workers=2)  # fmt: skip
    report = run_campaign(cfg)
    print(f"{policy:>5}: {report.counts}  makespan / lower bound: mean "
          f"{report.makespan_ratio.mean:.3f}, max {report.makespan_ratio.max:.2f}")  # fmt: skip

# %%
# ``report.to_dict()`` is the ``gridform/verify@1`` summary that
# ``gridform verify --out`` writes; ``timings=False`` leaves out what depends on
# the machine, so two runs of the same campaign compare equal:

print(sorted(report.to_dict(timings=False)))

# %%
# On a Dask cluster
# -----------------
# ``dask="local"`` starts a loopback ``LocalCluster``; ``dask="tcp://host:port"``
# joins a running scheduler. It needs the ``dask`` extra
# (``pip install 'gridform[dask]'``). **This part is not run by the documentation
# build**: a ``LocalCluster`` starts worker processes that re-import the main
# script, which here is the documentation build itself. Run it as a script of
# your own, under ``if __name__ == "__main__":``; ``make test-dask`` runs the same
# campaign on a ``LocalCluster`` in the tests (``tests/test_verify.py``)::
#
#     from gridform.verify import CampaignConfig, run_campaign
#
#     if __name__ == "__main__":
#         cfg = CampaignConfig(trials=1000, agents=(5, 50), seed=1, dask="local", workers=2)
#         print(run_campaign(cfg).counts)
#
# or from the command line::
#
#     gridform verify --trials 1000 --agents 5..50 --seed 1 --dask local

# %%
# Exhaustively, on a small grid
# -----------------------------
# Every obstacle pattern with up to one obstacle cell, every set of two start
# cells and every set of two target cells on a 2 x 3 grid (the documentation
# keeps it small; ``docs/completeness.md`` reports the 3 x 3 and 4 x 4 runs). Feasibility is decided
# independently of the planner (per free component, as many starts as targets);
# a *mismatch* would be a planner that disagrees.

ex = exhaustive_check((2, 3), 2, (0, 1), policy="safe")
print(f"{ex.cases} cases: {ex.counts}; infeasible expected {ex.infeasible_expected}, "
      f"mismatches {ex.mismatches}")  # fmt: skip
