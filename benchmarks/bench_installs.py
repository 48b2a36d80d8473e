"""The 10,000-agent solves of each install, one after the other (issue 23, point 4).

Design. Each interpreter given (``--python NAME=PATH``, e.g. the venv of a plain
``pip install gridform`` and one with an extra) runs ``gridform solve
--tswap-instance FILE --following --out PLAN --quiet`` as a new process on the
large random instances of ``benchmarks/large_instances.py`` (written to a temporary
folder, seeded), the interpreters interleaved instance by instance so that a change
of the machine's load hits both; wall time and peak RSS of each process
(``os.wait4``), the plan's makespan and sum of costs, and with ``--time-limit S``
also the same solve under ``--time-limit S`` (its exit code). ``--timeout`` stops a
run (reported as such).

Usage::

    python benchmarks/bench_installs.py --python plain=/work/venv-plain/bin/python \\
        --python new=/work/venv-new/bin/python [--maps Paris_1_256,den520d,warehouse-large]
        [-N 10000] [--seeds 0] [--time-limit 5] [--timeout 600]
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

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine_info


def run(cmd: list[str], timeout: float) -> tuple[int | None, float, float]:
    """(exit code or None if stopped, wall seconds, peak RSS MiB) of one process."""
    # (stderr is not read: a full pipe would block the child)
    t0 = time.perf_counter()
    # the install's own gridform: no PYTHONPATH of the caller's checkout
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = t0 + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            proc.kill()
            _, status, usage = os.wait4(proc.pid, 0)
            return None, time.perf_counter() - t0, usage.ru_maxrss / 1024
        time.sleep(0.05)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, time.perf_counter() - t0, usage.ru_maxrss / 1024


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--python", action="append", required=True, help="NAME=PATH")
    p.add_argument("--maps", default="Paris_1_256,den520d,warehouse-large")
    p.add_argument("-N", type=int, default=10_000)
    p.add_argument("--seeds", default="0")
    p.add_argument("--time-limit", type=float, default=None)
    p.add_argument("--timeout", type=float, default=600.0)
    args = p.parse_args(argv)
    from large_instances import write_instance

    pythons = [tuple(v.split("=", 1)) for v in args.python]
    print(machine_info())
    print("| map | seed | install | exit | wall s | peak RSS MiB | makespan | SoC |")
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.maps.split(","):
            for seed in (int(v) for v in args.seeds.split(",")):
                inst = write_instance(name, args.N, seed, Path(tmp))
                for label, py in pythons:
                    out = Path(tmp) / "plan.json"  # (removed before each run: no overwrite)
                    out.unlink(missing_ok=True)
                    base = [py, "-m", "gridform", "solve", "--tswap-instance", str(inst)]
                    base += ["--following", "--quiet"]
                    code, wall, rss = run([*base, "--out", str(out)], args.timeout)
                    mk = soc = "-"
                    if code == 0:
                        m = json.loads(out.read_text())["metrics"]
                        mk, soc = m.get("makespan", "-"), m.get("sum_of_costs", "-")
                    shown = "stopped" if code is None else code
                    print(f"| {name} | {seed} | {label} | {shown} | {wall:.1f} | {rss:.0f} "
                          f"| {mk} | {soc} |", flush=True)  # fmt: skip
                    if args.time_limit is not None:
                        lim = [*base, "--time-limit", f"{args.time_limit:g}"]
                        out.unlink(missing_ok=True)
                        code, wall, rss = run([*lim, "--out", str(out)], args.timeout)
                        shown = "stopped" if code is None else code
                        print(f"| {name} `--time-limit {args.time_limit:g}` | {seed} | {label} "
                              f"| {shown} | {wall:.1f} | {rss:.0f} | | |", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
