"""Fingerprints of the plans gridform makes on a fixed corpus, to prove a refactor changes none.

Every case runs the command line in a fresh interpreter (so no case depends on what an
earlier one imported), writes its plan file, and the fingerprint is the SHA-256 of that
file with the timings removed (``metrics.timings`` and every ``metrics.t_*``). A world
case fingerprints its run file the same way.

Usage::

    python benchmarks/plan_corpus.py --write benchmarks/plan_corpus.json   # before
    python benchmarks/plan_corpus.py --check benchmarks/plan_corpus.json   # after

``--check`` prints each case that differs and exits 1 if any does. ``--quick`` runs
only the cases that take under a few seconds each. ``--python`` runs the cases with
another interpreter (one with gridform installed).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "benchmarks"
TSWAP = SHARED / "tswap-instances"

#: (name, argv after ``gridform``, quick): the plan file is appended as ``--out FILE``
CASES: list[tuple[str, list[str], bool]] = []


def _add_cases() -> None:
    shapes = [("v", "line"), ("column", "line"), ("box", "diamond"), ("circle", "wedge")]
    for n in (6, 12, 20):
        for a, b in shapes:
            for pol in ("safe", "paper"):
                for follow in (False, True):
                    argv = ["transition", "--agents", str(n), "--from", a, "--to", b]
                    argv += ["--policy", pol] + (["--following"] if follow else [])
                    name = f"transition-{n}-{a}-{b}-{pol}{'-f' if follow else ''}"
                    CASES.append((name, argv, True))
    for n in (12, 20):
        for method in ("pipeline", "optimal"):
            argv = ["transition", "--agents", str(n), "--from", "column", "--to", "line"]
            argv += ["--method", method, "--improve", "2"]
            CASES.append((f"transition-{n}-column-line-{method}-i2", argv, True))
    CASES.append(("example-v_to_line", ["transition", str(ROOT / "examples/v_to_line.json")], True))
    CASES.append(
        ("example-counterexample", ["transition", str(ROOT / "examples/counterexample.json")], True)
    )
    small = [
        "random-32-32-20_30agents_1",
        "random-32-32-20_90agents_2",
        "random-64-64-20_110agents_3",
    ]
    mid = [
        "den520d_100agents_1",
        "brc202d_100agents_2",
        "lak303d_300agents_1",
        "random-64-64-20_1000agents_1",
        "den520d_1000agents_3",
        "lak303d_2000agents_1",
    ]
    for inst in small + mid:
        for follow in (False, True):
            argv = ["solve", "--tswap-instance", str(TSWAP / f"{inst}.txt")]
            argv += ["--following"] if follow else []
            CASES.append((f"solve-{inst}{'-f' if follow else ''}", argv, inst in small))
    for inst in small[:2]:
        argv = ["solve", "--tswap-instance", str(TSWAP / f"{inst}.txt"), "--policy", "paper"]
        CASES.append((f"solve-{inst}-paper", argv, True))


_add_cases()


def _strip_timings(obj: object) -> object:
    if isinstance(obj, dict):
        return {
            k: _strip_timings(v)
            for k, v in obj.items()
            if k != "timings" and not (isinstance(k, str) and k.startswith("t_"))
        }
    if isinstance(obj, list):
        return [_strip_timings(v) for v in obj]
    return obj


def without_timings(path: Path) -> str:
    """A plan or run file without its timings, as canonical JSON (keys sorted): what two
    plans are compared by (also ``tests/test_reproducible.py``)."""
    data = _strip_timings(json.loads(path.read_text(encoding="utf-8")))
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def fingerprint(path: Path) -> str:
    """SHA-256 of :func:`without_timings`."""
    return hashlib.sha256(without_timings(path).encode()).hexdigest()


def run_case(argv: list[str], python: str) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "plan.json"
        cmd = [python, "-m", "gridform", *argv, "--out", str(out), "--quiet"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if not out.exists():
            return f"no plan (exit {proc.returncode}): {proc.stderr.strip()[-200:]}"
        return fingerprint(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path, help="write the fingerprints to this JSON file")
    group.add_argument("--check", type=Path, help="compare with the fingerprints in this file")
    ap.add_argument("--quick", action="store_true", help="only the quick cases")
    ap.add_argument("--python", default=sys.executable, help="interpreter to run gridform with")
    ap.add_argument("-k", default="", help="only cases whose name contains this")
    args = ap.parse_args(argv)
    cases = [(n, a) for n, a, q in CASES if (q or not args.quick) and args.k in n]
    got: dict[str, str] = {}
    for name, case_argv in cases:
        got[name] = run_case(case_argv, args.python)
        print(f"{name}: {got[name][:16]}", flush=True)
    if args.write:
        old = json.loads(args.write.read_text()) if args.write.exists() else {}
        old.update(got)
        args.write.write_text(json.dumps(old, indent=1, sort_keys=True) + "\n")
        return 0
    want = json.loads(args.check.read_text())
    bad = [n for n in got if want.get(n) != got[n]]
    for n in bad:
        print(f"DIFFERS: {n}: {want.get(n, 'missing')[:16]} -> {got[n][:16]}")
    print(f"{len(got) - len(bad)} same, {len(bad)} different")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
