"""What creating gridform's dataclasses costs of ``import gridform`` (issue 14).

Design. Each of ``--repeat`` fresh processes wraps ``dataclasses._process_class``
(the function that builds a dataclass's generated methods, compiling each one)
before ``import gridform`` and times every class; the table gives, per class, the
fastest of the runs, and the sum of those minima beside the fastest whole import.

Usage::

    python benchmarks/bench_import_dataclasses.py [--repeat 7] [--top 10]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

PROBE = """
import time, dataclasses, json
orig = dataclasses._process_class
per = {}
def timed(cls, *a, **k):
    t0 = time.perf_counter()
    out = orig(cls, *a, **k)
    per[cls.__module__ + "." + cls.__qualname__] = time.perf_counter() - t0
    return out
dataclasses._process_class = timed
t0 = time.perf_counter()
import gridform
print(json.dumps([time.perf_counter() - t0, per]))
"""


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--top", type=int, default=10, help="the costliest classes listed")
    args = p.parse_args(argv)
    runs = []
    for _ in range(args.repeat):
        out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    best = {name: min(r[1][name] for r in runs) for name in runs[0][1]}
    total = sum(best.values())
    print(f"import gridform: fastest {min(r[0] for r in runs) * 1e3:.1f} ms of {args.repeat}")
    print(f"{len(best)} dataclasses: {total * 1e3:.1f} ms (sum of each class's fastest)")
    print("| class | ms |\n|---|---:|")
    for name in sorted(best, key=best.__getitem__, reverse=True)[: args.top]:
        print(f"| `{name}` | {best[name] * 1e3:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
