"""
Shape changes: the pipeline against the proven optimum
======================================================

Every ordered pair of the named shapes with 12 agents on the paper's 25 x 25 grid,
planned by the paper's pipeline (``method="pipeline"``) and by the default
``method="auto"``, which proves the least makespan where its exact model is small
enough. The table lists both makespans, the lower bound and whether the makespan
is proven optimal; the figure shows the pipeline's excess over the optimum.
Every plan passes the independent validator.
"""

import itertools

import matplotlib.pyplot as plt
import numpy as np

import gridform
from gridform.grid import FORMATION_NAMES, named_formation

N = 12
rows = []
for a, b in itertools.permutations(FORMATION_NAMES, 2):
    start, target = named_formation(a, N), named_formation(b, N)
    pipe = gridform.plan_transition(start, target, method="pipeline")
    auto = gridform.plan_transition(start, target)
    assert gridform.validate(pipe) == [] and gridform.validate(auto) == []
    rows.append((a, b, pipe.metrics.makespan, auto.metrics.makespan, auto.metrics.lb_makespan,
                 auto.metrics.optimal))  # fmt: skip

print(f"{'from':>8} {'to':>8} {'pipeline':>9} {'auto':>5} {'bound':>6} {'proven':>7}")
for a, b, p, q, lb, opt in rows:
    print(f"{a:>8} {b:>8} {p:>9} {q:>5} {lb:>6} {'yes' if opt else 'no':>7}")
ratio = np.array([p / q for _, _, p, q, _, _ in rows])
print(f"pipeline / auto: mean {ratio.mean():.2f}, max {ratio.max():.2f}; "
      f"proven optimal: {sum(r[5] for r in rows)} of {len(rows)}")  # fmt: skip

excess = np.zeros((len(FORMATION_NAMES), len(FORMATION_NAMES)))
for a, b, p, q, _, _ in rows:
    excess[FORMATION_NAMES.index(a), FORMATION_NAMES.index(b)] = p / q
fig, ax = plt.subplots(figsize=(6, 5))
im = ax.imshow(np.where(excess > 0, excess, np.nan), cmap="viridis")
ax.set_xticks(range(len(FORMATION_NAMES)), FORMATION_NAMES, rotation=45)
ax.set_yticks(range(len(FORMATION_NAMES)), FORMATION_NAMES)
ax.set_xlabel("to")
ax.set_ylabel("from")
ax.set_title(f"pipeline makespan / auto makespan, N = {N}")
fig.colorbar(im, ax=ax)
fig.tight_layout()
