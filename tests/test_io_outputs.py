"""Output files (``gridform.io.outputs``): checked before any work, written atomically.

One test per output example of issue 12: every subcommand refuses a bad set of
outputs before it plans or simulates anything, and a failure (or Ctrl-C) while
writing leaves the complete file or nothing.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from gridform.cli import main
from gridform.exceptions import InvalidInputError
from gridform.io import save_plan
from gridform.io.outputs import (
    atomic_output,
    check_output_folder,
    check_outputs,
    write_text_atomic,
)

DATA = Path(__file__).parent / "data"
CHANGE = ["--agents", "3", "--from", "line", "--to", "column"]

TINY = (Path(__file__).parent / "data" / "tiny-scenario.toml").read_text()


def _exit_2(argv: list[str], capsys: pytest.CaptureFixture[str], match: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err


def _boom(*args: object, **kwargs: object) -> object:
    raise AssertionError("the work started although an output was bad")


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# --------------------------------------------------------------------- the helper


def test_atomic_output_leaves_nothing_on_an_error_or_ctrl_c(tmp_path: Path) -> None:
    for exc in (RuntimeError("disk full"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with atomic_output(tmp_path / "a.gif") as tmp:
                tmp.write_bytes(b"GIF89a half")
                raise exc
        assert _names(tmp_path) == []


def test_atomic_output_keeps_the_old_file_until_the_new_one_is_complete(tmp_path: Path) -> None:
    path = write_text_atomic(tmp_path / "p.json", "old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(path, overwrite=True) as tmp:
            tmp.write_text("new, half")
            raise KeyboardInterrupt
    assert path.read_text() == "old" and _names(tmp_path) == ["p.json"]
    with pytest.raises(InvalidInputError, match="already exists"):
        write_text_atomic(path, "new")
    assert write_text_atomic(path, "new", overwrite=True).read_text() == "new"


def test_temporary_file_keeps_the_suffix(tmp_path: Path) -> None:
    with atomic_output(tmp_path / "x.png") as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and not tmp.exists()
        tmp.write_bytes(b"png")


def test_check_outputs_each_rule(tmp_path: Path) -> None:
    (tmp_path / "in.json").write_text("{}")
    with pytest.raises(InvalidInputError, match=r"--png .*b\.svg: the suffix '\.svg' is not"):
        check_outputs([("--png", tmp_path / "b.svg", (".png",))])
    with pytest.raises(InvalidInputError, match="--out and --png name the same file"):
        check_outputs([("--png", tmp_path / "x.png", ()), ("--out", tmp_path / "x.png", ())])
    with pytest.raises(InvalidInputError, match=r"the folder .* does not exist"):
        check_outputs([("--out", tmp_path / "nodir" / "a.json", ())])
    with pytest.raises(InvalidInputError, match="is an input file"):
        check_outputs(
            [("--out", tmp_path / "in.json", ())], inputs=[tmp_path / "in.json"], force=True
        )
    with pytest.raises(InvalidInputError, match="is a directory"):
        check_outputs([("--out", tmp_path, ())], force=True)
    assert check_outputs([("--out", tmp_path / "in.json", ())], force=True) == [
        tmp_path / "in.json"
    ]
    assert check_outputs([("--out", None, ())]) == []


def test_check_output_folder(tmp_path: Path) -> None:
    assert (
        check_output_folder(tmp_path / "new" / "deeper", ["run.json"])
        == tmp_path / "new" / "deeper"
    )
    (tmp_path / "run.json").write_text("{}")
    with pytest.raises(InvalidInputError, match=r"run\.json' exists; pass --force"):
        check_output_folder(tmp_path, ["run.json"])
    with pytest.raises(InvalidInputError, match="is a file, not a folder"):
        check_output_folder(tmp_path / "run.json", [])


# --------------------------------------------------------------------- transition


def test_transition_out_and_png_the_same_file(tmp_path: Path, capsys) -> None:
    x = tmp_path / "x.png"
    _exit_2(["transition", *CHANGE, "--out", str(x), "--png", str(x)], capsys, "same file")
    assert _names(tmp_path) == []


def test_transition_png_into_a_missing_folder_leaves_no_plan(tmp_path: Path, capsys) -> None:
    a = tmp_path / "a.json"
    argv = [
        "transition",
        *CHANGE,
        "--out",
        str(a),
        "--png",
        str(tmp_path / "nodir" / "a.png"),
    ]
    _exit_2(argv, capsys, "does not exist")
    assert _names(tmp_path) == []


def test_transition_out_and_mapf_vis_the_same_file(tmp_path: Path, capsys) -> None:
    s = tmp_path / "s"
    _exit_2(["transition", *CHANGE, "--out", str(s), "--mapf-vis", str(s)], capsys, "same file")
    assert _names(tmp_path) == []


def test_png_with_another_suffix_is_refused(tmp_path: Path, capsys) -> None:
    _exit_2(["transition", *CHANGE, "--png", str(tmp_path / "b.svg")], capsys, "'.svg' is not")
    assert _names(tmp_path) == []


def test_transition_never_writes_over_its_instance(tmp_path: Path, capsys) -> None:
    inst = tmp_path / "i.json"
    shutil.copy(DATA / "instance-ok.json", inst)
    _exit_2(["transition", str(inst), "--out", str(inst), "--force"], capsys, "is an input file")
    assert inst.read_bytes() == (DATA / "instance-ok.json").read_bytes()


def test_transition_png_is_complete_or_absent(tmp_path: Path, monkeypatch, capsys) -> None:
    import matplotlib.figure

    def interrupted(self: object, fname: object, **kwargs: object) -> None:
        Path(str(fname)).write_bytes(b"\x89PNG half")
        raise KeyboardInterrupt

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", interrupted)
    assert main(["transition", *CHANGE, "--png", str(tmp_path / "t.png"), "--quiet"]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert _names(tmp_path) == []


# --------------------------------------------------------------------- solve, verify


def test_solve_out_into_a_missing_folder_fails_before_planning(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    import gridform.cli._solve as solve_cli

    monkeypatch.setattr(solve_cli, "solve_unlabeled", _boom)
    argv = ["solve", "--map", str(DATA / "tiny-3x5.map"), "--scen", str(DATA / "tiny-3x5.scen"),
            "--out", str(tmp_path / "nodir" / "x.json")]  # fmt: skip
    _exit_2(argv, capsys, "does not exist")


def test_verify_out_is_not_replaced_and_its_folder_checked_first(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    import gridform.verify

    report = tmp_path / "rep.json"
    report.write_text("mine")
    monkeypatch.setattr(gridform.verify, "run_campaign", _boom)
    base = ["verify", "--trials", "3", "--agents", "3..4", "--workers", "1", "-q"]
    _exit_2([*base, "--out", str(report)], capsys, "already exists; pass --force")
    assert report.read_text() == "mine"
    _exit_2([*base, "--out", str(tmp_path / "nodir" / "r.json")], capsys, "does not exist")
    monkeypatch.undo()
    assert main([*base, "--out", str(report), "--force"]) == 0
    assert json.loads(report.read_text())["config"]["trials"] == 3


# --------------------------------------------------------------------- execute, export, view


def test_execute_export_view_check_their_outputs_first(tmp_path: Path, capsys) -> None:
    plan = tmp_path / "plan.json"
    shutil.copy(DATA / "plan-ok.json", plan)
    _exit_2(["execute", str(plan), "--png", str(tmp_path / "e.jpg")], capsys, "'.jpg' is not")
    _exit_2(["execute", str(plan), "--out", str(plan), "--force"], capsys, "is an input file")
    _exit_2(["export", str(plan), "--csv", str(tmp_path / "t.json")], capsys, "'.json' is not")
    argv = [
        "export",
        str(plan),
        "--csv",
        str(tmp_path / "a.csv"),
        "--json",
        str(tmp_path / "nodir/t.json"),
    ]
    _exit_2(argv, capsys, "does not exist")
    _exit_2(["view", str(plan), "--out", str(tmp_path / "page.txt")], capsys, "'.txt' is not")
    assert _names(tmp_path) == ["plan.json"]


# --------------------------------------------------------------------- simulate, demo


def test_demo_does_not_replace_a_users_files(tmp_path: Path, capsys) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.png").write_bytes(b"my picture")
    _exit_2(["demo", "corridor", "--out", str(mine), "-q", "--no-animation"], capsys, "--force")
    assert (mine / "summary.png").read_bytes() == b"my picture"
    assert main(["demo", "corridor", "--out", str(mine), "-q", "--no-animation", "--force"]) == 0
    assert (mine / "summary.png").read_bytes() != b"my picture"


def test_no_animation_leaves_no_stale_gif(tmp_path: Path) -> None:
    scen = tmp_path / "tiny.toml"
    scen.write_text(TINY)
    out = tmp_path / "out"
    assert main(["simulate", str(scen), "--out", str(out), "-q"]) in (0, 1)
    assert (out / "run.gif").exists()
    assert main(["simulate", str(scen), "--out", str(out), "-q", "--no-animation"]) == 2
    assert main(["simulate", str(scen), "--out", str(out), "-q", "--no-animation", "--force"]) in (
        0,
        1,
    )
    assert not (out / "run.gif").exists() and (out / "run.json").exists()


def test_simulate_interrupted_leaves_no_partial_gif(tmp_path: Path, monkeypatch) -> None:
    import gridform.viz.run as viz_run

    def interrupted(images: object, path: Path, fps: float) -> None:
        Path(path).write_bytes(b"GIF89a")  # a few bytes, then Ctrl-C
        raise KeyboardInterrupt

    monkeypatch.setattr(viz_run, "_save_gif", interrupted)
    scen = tmp_path / "tiny.toml"
    scen.write_text(TINY)
    out = tmp_path / "out"
    assert main(["simulate", str(scen), "--out", str(out), "-q"]) == 130  # one line, exit 130
    assert "run.gif" not in _names(out)
    assert not [n for n in _names(out) if n.startswith(".")]  # no temporary file left


def test_save_plan_is_atomic_on_ctrl_c(tmp_path: Path, monkeypatch) -> None:
    import gridform.io.jsonfmt as jsonfmt

    def interrupted(*args: object, **kwargs: object) -> str:
        raise KeyboardInterrupt

    plan = json.loads((DATA / "plan-ok.json").read_text())
    monkeypatch.setattr(jsonfmt, "_compact_text", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_plan(plan, tmp_path / "p.json")
    assert _names(tmp_path) == []
