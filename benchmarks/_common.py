"""Helpers shared by the benchmark scripts (not part of the gridform package).

Design. Each benchmark case that needs its own peak memory or a time limit runs in a
fresh Python process: the script calls itself with ``--worker JSON`` and the worker
prints one JSON line with its results and its peak RSS (``VmHWM``, see
:func:`peak_rss_mb`).
:func:`run_worker` starts it and enforces the timeout. The other helpers build
markdown (tables, the machine line, the exact command) and replace a section of
``docs/benchmarks.md`` between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "REPO",
    "SHARED",
    "command_line",
    "emit",
    "git_revision",
    "machine_info",
    "md_table",
    "peak_rss_mb",
    "random_instance",
    "replace_section",
    "run_worker",
    "worker_output",
]

REPO = Path(__file__).resolve().parents[1]
#: ``shared/benchmarks`` beside the repository (as on the developers' machines and CI)
SHARED = REPO.parent / "shared" / "benchmarks"


def peak_rss_mb() -> float:
    """Peak resident set size of this process in MiB.

    ``VmHWM`` of ``/proc/self/status`` where there is one: unlike
    ``getrusage(RUSAGE_SELF).ru_maxrss`` it is not inherited across ``fork`` +
    ``exec``, so a worker started by a big parent reports its own peak. Elsewhere
    ``ru_maxrss`` (KiB on Linux).
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def machine_info() -> str:
    """One line: CPU model, cores, memory, Python, numpy and scipy versions."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = f", {int(line.split()[1]) / 1024 / 1024:.0f} GiB RAM"
                break
    except OSError:
        pass
    import scipy

    return (
        f"{cpu}, {os.cpu_count()} cores{mem}; Linux {platform.release()}; "
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}"
    )


def load_note() -> str:
    """The 1-minute load average now, as a phrase for the report."""
    try:
        load = os.getloadavg()[0]
    except OSError:
        return "load average unknown"
    return f"1-minute load average {load:.1f} at the start"


def warm_up_memory(mib: int) -> float:
    """Touch ``mib`` MiB once and free them; returns the seconds it took.

    On the project's VM the first touch of memory that no process has used since
    boot costs about 4 ms per MiB (the host backs guest pages lazily), ten times a
    reuse; a fresh worker process then pays it inside the timed part. Touching the
    memory once before the runs makes the timings independent of what ran before.
    """
    t0 = time.perf_counter()
    if mib > 0:
        block = np.ones(mib * (1 << 20) // 8)
        del block
    return time.perf_counter() - t0


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    """The options every benchmark script has: ``--warm-up``, ``--write`` and the
    hidden ``--worker`` (a fresh process running one case)."""
    p.add_argument("--warm-up", type=int, default=2048, metavar="MIB", help="memory to touch first")
    p.add_argument("--write", metavar="DOC", help="replace this script's section of DOC")
    p.add_argument("--worker", help=argparse.SUPPRESS)


@dataclass(frozen=True)
class RunHeader:
    """What a report says about its own run: command, commit, load, memory warm-up."""

    command: str
    revision: str
    load: str
    warm_mib: int
    warm_seconds: float

    def lines(self, total: float) -> list[str]:
        """The report's ``Command:`` and ``Machine:`` lines, ``total`` seconds of run."""
        return [
            f"Command: `{self.command}` (total {total:.0f} s), gridform at {self.revision}.  ",
            f"Machine: {machine_info()}; {self.load}; {self.warm_mib} MiB of memory touched "
            f"first ({self.warm_seconds:.1f} s, see `warm_up_memory` in "
            "`benchmarks/_common.py`).",
        ]


def start_run(warm_mib: int) -> RunHeader:
    """Record command, commit and load, then warm the memory up (:func:`warm_up_memory`)."""
    command, revision, load = command_line(), git_revision(), load_note()
    return RunHeader(command, revision, load, warm_mib, warm_up_memory(warm_mib))


def git_revision() -> str:
    """The repository's commit, and the changed files under ``src/`` if any."""
    try:
        head = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "-C", str(REPO), "status", "--porcelain", "--", "src"],
            capture_output=True, text=True, check=True,
        ).stdout.split("\n")  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown commit"
    changed = [ln[3:] for ln in dirty if ln.strip()]
    if changed:
        return f"commit {head} with uncommitted changes in {', '.join(changed)}"
    return f"commit {head}"


def command_line() -> str:
    """The command that ran this script, relative to the repository root."""
    script = Path(sys.argv[0]).resolve()
    try:
        shown = str(script.relative_to(REPO))
    except ValueError:
        shown = str(script)
    return "python " + " ".join(shlex.quote(a) for a in [shown, *sys.argv[1:]])


def _is_number(v: Any) -> bool:
    if v is None or isinstance(v, (int, float)):
        return True
    try:
        float(str(v))
    except ValueError:
        return str(v) in ("", "-")
    return True


def md_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table (numbers right-aligned)."""

    def cell(v: Any) -> str:
        return "" if v is None else str(v)

    align = []
    for j in range(len(headers)):
        col = [r[j] for r in rows]
        numeric = bool(col) and all(_is_number(v) for v in col)
        align.append("---:" if numeric else "---")
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def emit(md: str, write: str | None, section: str) -> None:
    """Print the markdown ``md`` and, if ``write`` names a file, replace its ``section``."""
    import sys

    print(md)
    if write:
        replace_section(write, section, md)
        print(f"wrote section {section!r} of {write}", file=sys.stderr)


def replace_section(path: str | Path, name: str, text: str) -> None:
    """Put ``text`` between the markers ``<!-- name:start -->`` / ``<!-- name:end -->``.

    The file is created (with a title) if it does not exist; the markers are appended
    if absent.
    """
    path = Path(path)
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    doc = path.read_text(encoding="utf-8") if path.exists() else "# Benchmarks\n"
    block = f"{start}\n{text.rstrip()}\n{end}"
    if start in doc and end in doc:
        head, rest = doc.split(start, 1)
        _, tail = rest.split(end, 1)
        doc = head + block + tail
    else:
        doc = doc.rstrip() + "\n\n" + block + "\n"
    path.write_text(doc, encoding="utf-8")


def random_instance(
    n: int, density: float, rng: np.random.Generator, side: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random start and target formations of ``n`` agents on a ``(2n+1)`` square grid.

    With ``density > 0`` each cell is blocked with that probability and the agents are
    placed on the largest connected free region (so every target is reachable); the
    other free regions are blocked too. Start and target cells are drawn
    independently (they may overlap). Returns ``(blocked, start, target)``.
    """
    from scipy import ndimage

    side = 2 * n + 1 if side is None else side
    blocked = rng.random((side, side)) < density
    if density > 0:
        labels, _ = ndimage.label(~blocked)
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        blocked = labels != int(sizes.argmax())
    cells = np.argwhere(~blocked)
    start = cells[rng.choice(len(cells), n, replace=False)]
    target = cells[rng.choice(len(cells), n, replace=False)]
    return blocked, start.astype(np.int64), target.astype(np.int64)


def run_worker(script: str | Path, payload: dict[str, Any], timeout: float) -> dict[str, Any]:
    """Run ``script --worker JSON`` in a fresh process; its last JSON line, or an error.

    Returns ``{"error": "timeout", "wall": timeout}`` when the time limit is hit and
    ``{"error": "<last stderr line>"}`` when the worker fails.
    """
    cmd = [sys.executable, str(script), "--worker", json.dumps(payload)]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"error": "timeout", "wall": timeout}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        err = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"error": err, "wall": time.perf_counter() - t0}
    out: dict[str, Any] = json.loads(lines[-1])
    return out


def worker_output(result: dict[str, Any]) -> None:
    """Print a worker's result as the one JSON line :func:`run_worker` reads."""
    result = {**result, "peak_rss_mb": round(peak_rss_mb(), 1)}
    print(json.dumps(result), flush=True)
