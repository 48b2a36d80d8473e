"""Size and speed of the HTML viewer for N agents x K frames (random unit moves).

    .venv/bin/python benchmarks/bench_viewer.py [N K]

Prints the page size, the time to write it, and -- when /usr/bin/chromium and
playwright are there -- the time until the page has rendered frame 0 and the time of
one frame step, in headless Chromium (software rendering).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gridform.viz.viewer import write_viewer

ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def main() -> None:
    n, k_n = (int(a) for a in sys.argv[1:3]) if len(sys.argv) > 2 else (10_000, 300)
    rng = np.random.default_rng(0)
    side = int(np.ceil(np.sqrt(n))) * 3
    steps = rng.integers(-1, 2, size=(k_n - 1, n, 2)) * (rng.random((k_n - 1, n, 1)) < 0.5)
    grid = np.stack(np.divmod(np.arange(n), side // 3), axis=1) * 3 + side // 2
    traj = grid[None] + np.concatenate([np.zeros((1, n, 2), int), np.cumsum(steps, axis=0)])
    plan = {
        "format": "gridform/plan@1",
        "grid": {"rows": 3 * side, "cols": 3 * side},
        "start": traj[0].tolist(),
        "targets": traj[-1].tolist(),
        "trajectory": traj.tolist(),
    }
    out = Path(tempfile.mkdtemp()) / "bench.html"
    t0 = time.perf_counter()
    page = write_viewer(plan, out)
    t_write = time.perf_counter() - t0
    print(
        f"{n} agents x {k_n} frames: page {len(page.html) / 1e6:.2f} MB, written in {t_write:.2f} s"
    )
    if not Path("/usr/bin/chromium").exists():
        print("no /usr/bin/chromium: browser timings skipped")
        return
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        pg = b.new_page(viewport={"width": 1200, "height": 800})
        t0 = time.perf_counter()
        pg.goto(out.as_uri())
        pg.wait_for_function("document.getElementById('gridform-state').textContent.length > 0")
        t_load = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(10):
            pg.keyboard.press("ArrowRight")
        st = json.loads(pg.text_content("#gridform-state"))
        t_step = (time.perf_counter() - t0) / 10
        assert st["agents"] == traj[10].tolist()
        b.close()
    print(
        f"headless chromium: loaded and drew frame 0 in {t_load:.2f} s; "
        f"one step {1e3 * t_step:.0f} ms"
    )


if __name__ == "__main__":
    main()
