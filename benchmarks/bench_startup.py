"""Start-up and end-to-end times of the ``gridform`` command (issue 14).

Design. Each command runs ``--repeat`` times as a new process (``subprocess``);
the table gives the fastest and the median wall time, from process start to exit.
Rows: ``python -c "pass"`` and ``python -c "import numpy"`` (the floor on this
machine), ``python -c "import gridform"``, and ``gridform solve --tswap-instance
FILE --out PLAN`` (read, plan, validate, write the plan) on small TSWAP instances.
The import breakdown is ``python -X importtime -c "import gridform"``.

Bytecode: an installed package has its ``.pyc`` files; an editable checkout
writes them on first import unless ``PYTHONDONTWRITEBYTECODE`` is set (it is on
the development machines), and then every start compiles gridform's sources
again (about 50 ms more). The commands run with ``PYTHONPYCACHEPREFIX`` set to a
temporary folder and ``PYTHONDONTWRITEBYTECODE`` unset, after one warm-up run
each, so they measure the installed case; ``--no-bytecode`` measures the other.

Usage::

    python benchmarks/bench_startup.py [--repeat 7] [--compare OTHER/src] [--no-bytecode]
                                       [--write docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import SHARED, add_run_arguments, emit, md_table, start_run

SECTION = "bench_startup"
INSTANCES = ("random-32-32-20_30agents_1", "den520d_100agents_1", "brc202d_100agents_1")


def _run(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr.strip()[-300:]}")
    return time.perf_counter() - t0


def _times(cmd: list[str], repeat: int, envs: list[dict[str, str]]) -> list[list[float]]:
    """Wall times of ``cmd`` under each environment, the environments interleaved
    (so a change of the machine's load hits them alike), after one warm-up each."""
    for env in envs:
        _run(cmd, env)  # warm-up: writes the bytecode
    walls: list[list[float]] = [[] for _ in envs]
    for _ in range(repeat):
        for k, env in enumerate(envs):
            walls[k].append(_run(cmd, env))
    return walls


def _commands(py: str, tmp: str) -> list[tuple[str, list[str]]]:
    cmds = [
        ("python (nothing)", [py, "-c", "pass"]),
        ("import numpy", [py, "-c", "import numpy"]),
        ("import gridform", [py, "-c", "import gridform"]),
    ]
    for name in INSTANCES:
        inst = SHARED / "tswap-instances" / f"{name}.txt"
        cmd = [py, "-m", "gridform", "solve", "--tswap-instance", str(inst)]
        cmd += ["--out", str(Path(tmp) / "plan.json"), "--force", "--quiet", "--following"]
        cmds.append((f"gridform solve {name} --following", cmd))
    return cmds


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--no-bytecode", action="store_true", help="compile the sources at every start")
    p.add_argument(
        "--compare",
        metavar="SRC",
        help="also run every command with PYTHONPATH=SRC (another gridform's src/), "
        "interleaved with this one",
    )
    add_run_arguments(p)
    args = p.parse_args(argv)
    run = start_run(args.warm_up)
    t0 = time.perf_counter()
    cache = tempfile.TemporaryDirectory()
    env = dict(os.environ)
    if args.no_bytecode:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = cache.name
    envs = [env] if args.compare is None else [env, dict(env, PYTHONPATH=args.compare)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, cmd in _commands(sys.executable, tmp):
            walls = _times(cmd, args.repeat, envs)
            row = [label, f"{min(walls[0]):.3f}", f"{statistics.median(walls[0]):.3f}"]
            if args.compare is not None:
                row += [f"{min(walls[1]):.3f}", f"{statistics.median(walls[1]):.3f}"]
            rows.append(row)
    total = time.perf_counter() - t0
    cache.cleanup()
    bytecode = (
        "sources compiled at every start (`--no-bytecode`)"
        if args.no_bytecode
        else "with a bytecode cache, as an installed package has (one warm-up run each)"
    )
    headers = ["command", "fastest s", "median s"]
    if args.compare is not None:
        headers += ["`--compare` fastest s", "`--compare` median s"]
    text = [
        "## Start-up and end-to-end (`benchmarks/bench_startup.py`)",
        "",
        *run.lines(total),
        "",
        f"Wall time of each command as a new process, fastest and median of {args.repeat}, "
        f"{bytecode}; "
        "`gridform solve` reads the instance, plans, validates and writes the plan "
        "(`gridform/plan@2`). The floor is Python with numpy; `gridform solve` also "
        "imports `scipy.sparse` (the DES model's matrices) and, for searches too large "
        "for the numpy BFS, `scipy.sparse.csgraph`."
        + (
            f" `--compare {args.compare}`: the same commands with that gridform, "
            "interleaved run by run."
            if args.compare is not None
            else ""
        ),
        "",
        md_table(headers, rows),
    ]
    emit("\n".join(text) + "\n", args.write, SECTION)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
