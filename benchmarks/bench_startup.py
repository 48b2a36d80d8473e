"""Start-up and end-to-end times of the ``gridform`` command (issue 14).

Design. Each command runs ``--repeat`` times as a new process (``subprocess``);
the first table gives the fastest and the median wall time, from process start to
exit, and the median CPU time (user + system of the process, from
``getrusage(RUSAGE_CHILDREN)`` before and after), which
the other jobs of a shared machine disturb less than the wall time. Rows:
``python -c "pass"`` and ``python -c "import numpy"`` (the floor on this machine),
``python -c "import gridform"``, and ``gridform solve --tswap-instance FILE --out
PLAN`` (read, plan, validate, write the plan) on small TSWAP instances.

The second table says where the time of each ``gridform solve`` goes: the same
command run through a small driver (``DRIVER``: ``gridform.cli.entry`` with timers
around the CLI's steps, under ``python -X importtime``), medians over the repeats.
*start-up*: from the parent's ``Popen`` to the driver's first line (interpreter and
``site``; ``time.perf_counter`` is the system's monotonic clock on Linux, the same
in both processes); *import gridform*; *CLI parser* (the subcommand's module and
``argparse``); *read*; *plan: imports*: the modules the planner imports on first use
(``scipy.sparse`` and its sub-packages, ...), their cumulative ``-X importtime``;
*plan: rest*; *validate*; *write*; *exit* (interpreter shutdown). ``-X importtime``
itself adds a little to every import.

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
import json
import os
import resource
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

#: ``python -c DRIVER solve ...``: ``gridform solve`` (``gridform.cli.entry``, as the
#: program runs it) with timers around its steps; prints one JSON line (the times,
#: and the modules the planning imported)
DRIVER = """
import time
T0 = time.perf_counter()
import sys, json
import gridform
T1 = time.perf_counter()
import gridform.cli as cli
import gridform.cli._solve as solve
times = {"import gridform": T1 - T0}
new = []
def timed(mod, name, label, record=False):
    f = getattr(mod, name)
    def g(*a, **k):
        before = set(sys.modules) if record else None
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            times[label] = times.get(label, 0.0) + time.perf_counter() - t
            if record:
                new.extend(sorted(set(sys.modules) - before))
    setattr(mod, name, g)
timed(cli, "build_parser", "CLI parser")
timed(solve, "_instance", "read")
timed(solve, "solve_unlabeled", "plan", record=True)
timed(solve, "validate", "validate")
timed(solve, "save_plan", "write")
code = cli.entry()  # what the gridform program runs
print(json.dumps({"t0": T0, "end": time.perf_counter(), "times": times, "new": new,
                  "code": code}))
"""


def _cpu_of_children() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of ``cmd`` as a new process."""
    cpu0, t0 = _cpu_of_children(), time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall, cpu = time.perf_counter() - t0, _cpu_of_children() - cpu0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr.strip()[-300:]}")
    return wall, cpu


def _times(cmd: list[str], repeat: int, envs: list[dict[str, str]]) -> list[list[tuple]]:
    """(wall, CPU) of ``cmd`` under each environment, the environments interleaved
    (so a change of the machine's load hits them alike), after one warm-up each."""
    for env in envs:
        _run(cmd, env)  # warm-up: writes the bytecode
    runs: list[list[tuple]] = [[] for _ in envs]
    for _ in range(repeat):
        for k, env in enumerate(envs):
            runs[k].append(_run(cmd, env))
    return runs


def _solve_args(name: str, tmp: str) -> list[str]:
    inst = SHARED / "tswap-instances" / f"{name}.txt"
    out = str(Path(tmp) / "plan.json")
    args = ["solve", "--tswap-instance", str(inst), "--out", out]
    return [*args, "--force", "--quiet", "--following"]


def _commands(py: str, tmp: str) -> list[tuple[str, list[str]]]:
    cmds = [
        ("python (nothing)", [py, "-c", "pass"]),
        ("import numpy", [py, "-c", "import numpy"]),
        ("import gridform", [py, "-c", "import gridform"]),
    ]
    for name in INSTANCES:
        cmd = [py, "-m", "gridform", *_solve_args(name, tmp)]
        cmds.append((f"gridform solve {name} --following", cmd))
    return cmds


def _top_level_imports(stderr: str) -> dict[str, float]:
    """Cumulative seconds of each import that ran outside another import (``-X
    importtime`` lines without indentation), by module name."""
    out: dict[str, float] = {}
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        _, cumulative, name = line[len("import time:") :].split("|")
        if not name.startswith("  "):  # one space after the bar: depth 0
            out[name.strip()] = int(cumulative) / 1e6
    return out


def _phases(py: str, name: str, tmp: str, env: dict[str, str]) -> dict[str, float]:
    """One driver run of ``gridform solve`` on ``name``: seconds per phase."""
    cmd = [py, "-X", "importtime", "-c", DRIVER, *_solve_args(name, tmp)]
    t_spawn = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    t_exit = time.perf_counter()
    if done.returncode != 0:
        raise SystemExit(f"driver on {name} failed: {done.stderr.strip()[-300:]}")
    rec = json.loads(done.stdout.strip().splitlines()[-1])
    imports = _top_level_imports(done.stderr)
    t = dict(rec["times"])
    lazy = sum(imports.get(m, 0.0) for m in rec["new"])
    phases = {
        "start-up": rec["t0"] - t_spawn,
        "import gridform": t["import gridform"],
        "CLI parser": t["CLI parser"],
        "read": t["read"],
        "plan: imports": lazy,
        "plan: rest": t["plan"] - lazy,
        "validate": t["validate"],
        "write": t["write"],
        "exit": t_exit - rec["end"],
    }
    phases["total"] = t_exit - t_spawn
    return phases


def _phase_table(py: str, repeat: int, env: dict[str, str], tmp: str) -> str:
    rows = []
    keys: list[str] = []
    for name in INSTANCES:
        _phases(py, name, tmp, env)  # warm-up
        runs = [_phases(py, name, tmp, env) for _ in range(repeat)]
        keys = list(runs[0])
        rows.append([name, *(f"{statistics.median(r[k] for r in runs):.3f}" for k in keys)])
    return md_table(["instance (`--following`)", *(f"{k} s" for k in keys)], rows)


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
            runs = _times(cmd, args.repeat, envs)
            row = [label]
            for r in runs:
                walls, cpus = [w for w, _ in r], [c for _, c in r]
                row += [f"{min(walls):.3f}", f"{statistics.median(walls):.3f}"]
                row += [f"{statistics.median(cpus):.3f}"]
            rows.append(row)
        phases = _phase_table(sys.executable, args.repeat, env, tmp)
    total = time.perf_counter() - t0
    cache.cleanup()
    bytecode = (
        "sources compiled at every start (`--no-bytecode`)"
        if args.no_bytecode
        else "with a bytecode cache, as an installed package has (one warm-up run each)"
    )
    headers = ["command", "fastest s", "median s", "median CPU s"]
    if args.compare is not None:
        headers += ["`--compare` fastest s", "`--compare` median s", "`--compare` median CPU s"]
    text = [
        "## Start-up and end-to-end (`benchmarks/bench_startup.py`)",
        "",
        *run.lines(total),
        "",
        f"Wall time of each command as a new process, fastest and median of {args.repeat}, "
        f"and the median CPU time (user + system), {bytecode}; "
        "`gridform solve` reads the instance, plans, validates and writes the plan "
        "(`gridform/plan@2`). The floor is Python with numpy; `gridform solve` also "
        "loads scipy's compiled assignment module alone (`gridform._scipy_lsa`, "
        "without `scipy.optimize`)."
        + (
            f" `--compare {args.compare}`: the same commands with that gridform, "
            "interleaved run by run."
            if args.compare is not None
            else ""
        ),
        "",
        md_table(headers, rows),
        "",
        f"Where the time of `gridform solve` goes (medians of {args.repeat} driver runs "
        "under `-X importtime`, this gridform; see the script's docstring):",
        "",
        phases,
    ]
    emit("\n".join(text) + "\n", args.write, SECTION)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
