"""
The counterexample to Theorem 1
===============================

``examples/counterexample.json``: two agents on a 3 x 4 grid. Under the paper's
p-invariant LBFS dispatching the token of the shared cell (0, 1) goes to agent 1,
but agent 1 can only get there through (1, 1), where agent 0 stands waiting for
that token: the schedule deadlocks at step 0 (left; the arrows are the waiting
relation). ``policy="safe"`` completes it at the lower bound (right).
"""

from pathlib import Path

import matplotlib.pyplot as plt

import gridform
from gridform.io import load_instance


def repo_file(relative: str) -> Path:
    """A file of the gridform checkout this script runs in (the build runs it in examples/)."""
    for folder in (Path.cwd(), *Path.cwd().parents):
        if (folder / relative).exists():
            return folder / relative
    raise FileNotFoundError(f"{relative}: run this script from inside the gridform repository")


inst = load_instance(repo_file("examples/counterexample.json"))
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
for ax, policy in ((left, "paper"), (right, "safe")):
    plan = gridform.plan_transition(inst.start, inst.target, inst.obstacles, shape=inst.shape,
                                    policy=policy)  # fmt: skip
    plan.plot(ax=ax, annotate=True)
    ax.set_title(f'policy="{policy}": {ax.get_title()}')
    print(f"{policy}: {plan.status}", "| violations:", gridform.validate(plan))
    if plan.deadlock is not None:
        print(plan.deadlock.describe())
fig.tight_layout()
