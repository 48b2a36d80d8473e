"""``method="auto"`` against ``"pipeline"`` on the TSWAP instances (``gridform solve``).

For the first ``--instances`` instances of each TSWAP group (the files
``<map>_<N>agents_<k>.txt`` in ``../shared/benchmarks/tswap-instances``), solve with
both methods under ``--following`` (TSWAP's semantics, the default) or the
paper's rule, and report makespans, the lower bound and the wall time of each.
Writes the section ``auto_mapf`` of ``--write``.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import SHARED, add_run_arguments, emit, md_table, start_run


def main() -> None:
    from gridform.io import load_tswap
    from gridform.mapf import solve_unlabeled
    from gridform.validator import validate

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--instances", type=int, default=1, metavar="K", help="per TSWAP group")
    p.add_argument("--max-agents", type=int, default=2000)
    p.add_argument("--strict", action="store_true", help="the paper's rule (following=False)")
    add_run_arguments(p)
    args = p.parse_args()
    header = start_run(args.warm_up)
    t_all = time.perf_counter()
    folder = SHARED / "tswap-instances"
    groups: dict[str, list[Path]] = {}
    for f in sorted(folder.glob("*.txt")):
        m = re.match(r"(.+)_(\d+)agents_(\d+)\.txt$", f.name)
        if m and int(m.group(2)) <= args.max_agents:
            groups.setdefault(f"{m.group(1)} {m.group(2)}", []).append(f)
    rows = []
    following = not args.strict
    for _name, files in sorted(groups.items(), key=lambda kv: (int(kv[0].split()[-1]), kv[0])):
        files.sort(key=lambda f: int(re.search(r"_(\d+)\.txt$", f.name).group(1)))
        for f in files[: args.instances]:
            inst = load_tswap(f)
            blocked, starts, goals = inst.obstacles, inst.start, inst.target
            row = [f.name]
            for method in ("pipeline", "auto"):
                t0 = time.perf_counter()
                plan = solve_unlabeled(starts, goals, blocked, following=following, method=method)
                wall = time.perf_counter() - t0
                assert validate(plan) == [], (f.name, method)
                m = plan.metrics
                row += [m.makespan, f"{wall:.2f}"]
            row += [m.lb_makespan, "yes" if m.optimal else "no"]
            rows.append(row)
            print(" ".join(map(str, row)), file=sys.stderr, flush=True)
    md = "\n".join([
        f"### `auto` on the TSWAP instances (`bench_auto_mapf.py`, following={following})", "",
        *header.lines(time.perf_counter() - t_all), "",
        md_table(["instance", "pipeline", "pipeline s", "auto", "auto s", "lower bound",
                  "auto proven optimal"], rows),
    ])  # fmt: skip
    emit(md, args.write, "auto_mapf" + ("_strict" if args.strict else ""))


if __name__ == "__main__":
    main()
