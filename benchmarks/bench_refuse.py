"""How long gridform takes to read, check and refuse a huge instance file (issue 12).

Design. A ``gridform/instance@1`` file of N agents (rows of 2000 cells, the start
cells in the top half of the grid, the targets in the bottom half) is written to a
temporary folder, once as it is and once with its last target cell a copy of the
first (a duplicate, which the reader must find). Each row of the table runs in a
fresh process with ``PYTHONPATH`` set to a source tree (``--src``, default this
checkout's ``src``; ``--compare OTHER/src`` adds the same rows for another tree,
e.g. the main branch before a change), and reports the fastest of ``--repeat``
runs:

- ``parse``: :func:`gridform.io.load_json` (the JSON, its depth check);
- ``check``: :func:`gridform.io.jsonfmt.instance_from_dict` on the parsed dict
  (cells are integer pairs, on the grid, distinct, not on obstacles);
- ``refuse (CLI)``: the wall time of ``gridform transition FILE`` from process start
  to its exit 2 with one line (the planner's memory estimate refuses N x N);
- ``duplicate``: :func:`gridform.io.load_instance` of the file with the duplicate,
  until its FileFormatError.

Usage::

    python benchmarks/bench_refuse.py [--agents 1000000 100000] [--repeat 3]
                                      [--src src] [--compare /work/main/src]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
COLS = 2000

_WORKER = r"""
import json, sys, time
import gridform
from gridform.exceptions import FileFormatError
from gridform.io import load_instance, load_json
from gridform.io.jsonfmt import instance_from_dict
path, dup = sys.argv[1], sys.argv[2]
t0 = time.perf_counter(); d = load_json(path); t1 = time.perf_counter()
inst = instance_from_dict(d, source=path); t2 = time.perf_counter()
try:
    load_instance(dup)
    raise SystemExit("the duplicate was not found")
except FileFormatError as exc:
    t3 = time.perf_counter()
    assert "are both" in str(exc), exc
print(json.dumps({"parse": t1 - t0, "check": t2 - t1, "duplicate": t3 - t2,
                  "from": gridform.__file__}))
"""


def _write_instances(n: int, folder: Path) -> tuple[Path, Path]:
    rows = 2 * (n // COLS + 1)
    half = rows // 2
    cells = [[i // COLS, i % COLS] for i in range(n)]
    d = {
        "format": "gridform/instance@1",
        "grid": {"rows": rows, "cols": COLS},
        "start": cells,
        "target": [[r + half, c] for r, c in cells],
        "obstacles": [],
    }
    ok = folder / f"n{n}.json"
    ok.write_text(json.dumps(d))
    d["target"][-1] = list(d["target"][0])
    dup = folder / f"n{n}_dup.json"
    dup.write_text(json.dumps(d))
    return ok, dup


def _env(src: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(src)
    return env


def _measure(src: Path, ok: Path, dup: Path, repeat: int) -> dict[str, float]:
    best: dict[str, float] = {}
    for _ in range(repeat):
        out = subprocess.run(
            [sys.executable, "-c", _WORKER, str(ok), str(dup)],
            env=_env(src), capture_output=True, text=True, check=True,
        )  # fmt: skip
        times = json.loads(out.stdout.strip().splitlines()[-1])
        if not Path(times.pop("from")).is_relative_to(src):
            raise SystemExit(f"gridform was not imported from {src}")
        for key, value in times.items():
            best[key] = min(best.get(key, float("inf")), value)
        code = "import sys; from gridform.cli import main; sys.exit(main())"
        t0 = time.perf_counter()
        cli = subprocess.run(
            [sys.executable, "-c", code, "transition", str(ok)],
            env=_env(src), capture_output=True, text=True,
        )  # fmt: skip
        wall = time.perf_counter() - t0
        if cli.returncode != 2 or len(cli.stderr.strip().splitlines()) != 1:
            raise SystemExit(f"expected exit 2 and one line, got {cli.returncode}: {cli.stderr}")
        best["refuse (CLI)"] = min(best.get("refuse (CLI)", float("inf")), wall)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[1_000_000, 100_000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--src", type=Path, default=REPO / "src")
    ap.add_argument("--compare", type=Path, default=None, help="another tree's src folder")
    args = ap.parse_args()
    trees = [("this", args.src)] + ([("compare", args.compare)] if args.compare else [])
    cols = ["parse", "check", "refuse (CLI)", "duplicate"]
    print("| agents | tree | " + " | ".join(f"{c} (s)" for c in cols) + " |")
    print("|---:|---|" + "---:|" * len(cols))
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.agents:
            ok, dup = _write_instances(n, Path(tmp))
            for label, src in trees:
                best = _measure(src.resolve(), ok, dup, args.repeat)
                cells = " | ".join(f"{best[c]:.2f}" for c in cols)
                print(f"| {n} | {label} ({src}) | {cells} |", flush=True)


if __name__ == "__main__":
    main()
