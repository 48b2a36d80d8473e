"""A plan depends only on its inputs and options (issue 23, points 2 and 3).

Each case runs in a fresh interpreter (``subprocess``), so what one imported cannot
reach another, and compares the plan files byte for byte, timings removed (as
``benchmarks/plan_corpus.py`` fingerprints them): across import orders (scipy's
optimize and csgraph imported first; a large assignment and search first in the
same process; scipy's assignment is loaded alone unless ``scipy.optimize`` was
imported first, see ``gridform._scipy_lsa``), across the sparse path's sizes, and
across ``--workers 1`` and ``2``. Then the limits with every optional library made
unimportable (a blocking import hook on ``PYTHONPATH``): a dense assignment that cannot
end in time is refused with exit 4.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from types import ModuleType

import pytest

from gridform.cli import EXIT_TIME_LIMIT

ROOT = Path(__file__).resolve().parents[1]
TSWAP = ROOT.parent / "shared" / "benchmarks" / "tswap-instances"

#: the extras' top-level modules: a plain ``pip install gridform`` has none of them
OPTIONAL = ("dask", "distributed", "yaml", "imageio", "imageio_ffmpeg", "mcap", "rclpy")

#: ``python -c DRIVER OUT PRE SPARSE POLICY``: plan one random instance with
#: ``solve_unlabeled`` after ``PRE`` (``none``, ``scipy``: import scipy.optimize and
#: csgraph first, ``large``: run a large assignment and a large search first) with
#: the threshold ``SPARSE_ABOVE`` (``-`` keeps it), and save the plan to ``OUT``
DRIVER = textwrap.dedent(
    """
    import sys
    import numpy as np
    import gridform.assignment as asg
    from gridform.io import save_plan
    from gridform.mapf import solve_unlabeled

    out, pre, sparse, policy = sys.argv[1:]
    if pre == "scipy":
        import scipy.optimize, scipy.sparse.csgraph  # noqa: F401
    elif pre == "large":  # a large dense assignment and a large search, same process
        rng = np.random.default_rng(1)
        asg.assign_targets(rng.integers(0, 50, size=(300, 300)).astype(float))
        free = np.ones((120, 120), bool)
        cells = rng.permutation(np.argwhere(free))
        asg.bfs_assignment(free, cells[:800], cells[800:1600], objective="sum")
    if sparse != "-":
        asg.SPARSE_ABOVE = int(sparse)
    rng = np.random.default_rng(7)
    blocked = rng.random((24, 26)) < 0.2
    cells = rng.permutation(np.argwhere(~blocked))
    from gridform.graph import free_labels
    lab = free_labels(~blocked)
    big = np.bincount(lab[lab > 0]).argmax()
    cells = cells[lab[cells[:, 0], cells[:, 1]] == big]
    s, t = cells[:60], cells[60:120]
    plan = solve_unlabeled(s, t, blocked, following=policy == "f", policy="safe"
                           if policy != "paper" else "paper")
    assert plan.status == "done"
    save_plan(plan, out)
    """
)


def _corpus() -> ModuleType:
    """benchmarks/plan_corpus.py, whose ``without_timings`` the plans are compared by."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "plan_corpus.py"
    spec = importlib.util.spec_from_file_location("plan_corpus", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_without_timings = _corpus().without_timings


def _env(block: Path | None = None) -> dict[str, str]:
    env = dict(os.environ)
    src = str(ROOT / "src")
    paths = [str(block)] if block is not None else []
    env["PYTHONPATH"] = os.pathsep.join([*paths, src, env.get("PYTHONPATH", "")])
    return env


def _drive(tmp: Path, name: str, *args: str) -> str:
    out = tmp / f"{name}.json"
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, str(out), *args],
        env=_env(),
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return _without_timings(out)


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["f", "safe", "paper"])
def test_the_plan_is_the_same_in_every_import_order(tmp_path, policy):
    want = _drive(tmp_path, "plain", "none", "-", policy)
    variants = {"scipy first": ("scipy", "-"), "a large case first": ("large", "-")}
    for name, args in variants.items():
        got = _drive(tmp_path, name.replace(" ", "_"), *args, policy)
        assert got == want, name


@pytest.mark.slow
def test_the_sparse_path_is_the_same_in_every_import_order(tmp_path):
    """The sparse path (OR-Tools' matching, its only backend) forced on 60 agents."""
    want = _drive(tmp_path, "plain", "none", "5", "safe")
    for pre in ("scipy", "large"):
        assert _drive(tmp_path, pre, pre, "5", "safe") == want, pre


def _gridform(args: list[str], tmp: Path, block: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gridform", *args],
        cwd=tmp,
        env=_env(block),
        capture_output=True,
        text=True,
        check=False,
    )


@pytest.mark.slow
@pytest.mark.parametrize("following", [True, False])
def test_the_plan_is_the_same_with_one_or_two_workers(tmp_path, following):
    inst = TSWAP / "random-32-32-20_90agents_2.txt"
    if not inst.exists():
        pytest.skip(f"{inst} is missing (../shared/benchmarks)")
    flag = ["--following"] if following else []
    plans = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}.json"
        args = ["solve", "--tswap-instance", str(inst), *flag, "--workers", workers]
        res = _gridform([*args, "--out", str(out), "--quiet"], tmp_path)
        assert res.returncode == 0, res.stderr
        plans.append(_without_timings(out))
    assert plans[0] == plans[1]


def _blocker(tmp: Path, names: tuple[str, ...]) -> Path:
    """A ``sitecustomize`` folder whose import hook makes ``names`` unimportable."""
    folder = tmp / "block"
    folder.mkdir()
    (folder / "sitecustomize.py").write_text(
        textwrap.dedent(
            f"""
            import sys

            class _Block:
                names = {names!r}

                def find_spec(self, name, path=None, target=None):
                    if name.split(".")[0] in self.names:
                        raise ImportError(f"{{name}} is blocked (a plain install)")
                    return None

            sys.meta_path.insert(0, _Block())
            """
        ),
        encoding="utf-8",
    )
    return folder


def test_the_blocker_blocks(tmp_path):
    block = _blocker(tmp_path, OPTIONAL)
    proc = subprocess.run(
        [sys.executable, "-c", "import yaml"], env=_env(block), capture_output=True, text=True
    )
    assert proc.returncode != 0 and "yaml is blocked" in proc.stderr


@pytest.mark.slow
def test_time_limit_refuses_a_dense_assignment_without_the_extras(tmp_path):
    """2000 agents under the paper's policy: one dense 2000 x 2000 assignment, about
    2 s by its estimate, cannot end within a 1 s limit: refused (exit 4, one line)
    before it starts, with every optional library unimportable."""
    inst = TSWAP / "lak303d_2000agents_1.txt"
    if not inst.exists():
        pytest.skip(f"{inst} is missing (../shared/benchmarks)")
    block = _blocker(tmp_path, OPTIONAL)
    args = ["solve", "--tswap-instance", str(inst), "--policy", "paper", "--time-limit", "1"]
    res = _gridform([*args, "--out", "p.json"], tmp_path, block)
    assert res.returncode == EXIT_TIME_LIMIT, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert "a dense 2000 x 2000 assignment would take about" in lines[0]
    assert "--time-limit" in lines[0]
    assert not (tmp_path / "p.json").exists()
