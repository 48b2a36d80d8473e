"""Speed of :func:`gridform.viz.animate_run` (GIF): wall time per run and per frame.

Design. Synthetic runs in the run format (``gridform/run@1``): a group of 9 agents
(a 3 x 3 block) moves one column to the right per frame along the middle row of a
world whose top row is blocked, with one moving obstacle; every frame differs from
the one before, so pillow merges no pictures and the GIF has one frame per frame.
Each case writes the GIF ``--repeat`` times into a temporary folder (after one
warm-up that imports matplotlib and pillow); the table gives the fastest and the
median wall time and the median per frame. This replaces the wall-time assert that
``tests/test_viz.py`` had (``test_animate_run_is_fast``: under 5 s for the 100-frame,
40 x 110 case), which failed on a busy machine.

Usage::

    .venv/bin/python benchmarks/bench_animate.py [--repeat 5] [--dpi 80]
                                                 [--write docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import add_run_arguments, emit, md_table, start_run

SECTION = "bench_animate"
#: (frames, rows, cols, window): the old test's case first (the default window: the
#: group's neighbourhood on worlds over 64 cells a side), a longer run, and whole
#: worlds in the picture (60 x 60 by default, 40 x 110 by ``window``)
CASES = (
    (100, 40, 110, None),
    (300, 40, 330, None),
    (100, 60, 60, None),
    (100, 40, 110, (40, 110)),
)
BLOCK = [[dr, dc] for dr in (-1, 0, 1) for dc in (-1, 0, 1)]


def synthetic_run(n_frames: int, rows: int, cols: int) -> dict[str, Any]:
    """A run of ``n_frames`` frames: a 3 x 3 group moving right one column a frame."""
    mid = rows // 2
    frames = []
    for k in range(n_frames):
        c = 2 + k % (cols - 4)
        frames.append(
            {
                "t": k,
                "step": k // 2,
                "center": [mid, c],
                "agents": [[mid + dr, c + dc] for dr, dc in BLOCK],
                "moving_obstacles": [[rows - 2 - (k // 2) % (rows - 3), cols - 3]],
            }
        )
    return {
        "format": "gridform/run@1",
        "world": {"rows": rows, "cols": cols, "blocked": [[0, c] for c in range(cols)]},
        "moves_per_step": 2,
        "desired": BLOCK,
        "goal": [mid, cols - 2],
        "frames": frames,
        "status": "done",
        "metrics": {},
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=5, help="timed runs per case")
    p.add_argument("--dpi", type=int, default=80, help="animate_run's dpi")
    add_run_arguments(p)
    args = p.parse_args(argv)
    header = start_run(args.warm_up)
    from PIL import Image

    from gridform.viz import animate_run

    t_all = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.gif"
        animate_run(synthetic_run(5, 10, 20), out, dpi=args.dpi)  # warm-up: imports
        for n_frames, n_rows, n_cols, window in CASES:
            run = synthetic_run(n_frames, n_rows, n_cols)
            walls = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                animate_run(run, out, dpi=args.dpi, window=window)
                walls.append(time.perf_counter() - t0)
            with Image.open(out) as im:
                written, size = im.n_frames, im.size
            med = statistics.median(walls)
            rows.append(
                [
                    f"{n_frames} frames, {n_rows} x {n_cols}",
                    "default" if window is None else f"{window[0]} x {window[1]}",
                    written,
                    f"{size[0]} x {size[1]}",
                    f"{min(walls):.2f}",
                    f"{med:.2f}",
                    f"{1000 * med / n_frames:.1f}",
                ]
            )
    headers = ["run", "window", "GIF frames", "pixels", "fastest s", "median s", "ms / frame"]
    table = md_table(headers, rows)
    md = "\n".join(
        [
            "## Run animations (`benchmarks/bench_animate.py`)",
            "",
            *header.lines(time.perf_counter() - t_all),
            "",
            f"`animate_run(run, 'x.gif', dpi={args.dpi})`, {args.repeat} timed runs per case.",
            "",
            table,
        ]
    )
    emit(md, args.write, SECTION)
    return 0


if __name__ == "__main__":
    sys.exit(main())
