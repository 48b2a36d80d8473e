"""What a ``gridform`` command costs around its work (issue 14): one subcommand's
module, and no shutdown collection in the program itself."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import gridform.cli
from gridform.cli import _MODULE_OF, build_parser, entry, main

DATA = Path(__file__).resolve().parent / "data"


def _commands(parser) -> dict:
    sub = next(a for a in parser._actions if a.dest == "command")
    return dict(sub.choices)


def test_every_command_has_its_module_in_the_table() -> None:
    # a command missing from _MODULE_OF would still work (the whole parser), but slowly
    assert set(_commands(build_parser())) == set(_MODULE_OF)
    for command in _MODULE_OF:
        assert command in _commands(build_parser(command)), command


def test_a_known_command_builds_only_its_own_parser() -> None:
    assert set(_commands(build_parser("solve"))) == {"solve"}
    assert set(_commands(build_parser("demo"))) == {"simulate", "demo"}  # one module
    assert set(_commands(build_parser("no-such-command"))) == set(_MODULE_OF)


def test_a_command_imports_no_other_subcommand_module() -> None:
    code = (
        "import sys, json; from gridform.cli import main; "
        "rc = main(['transition', '--agents', '3', '--from', 'line', '--to', 'column', "
        "'--quiet']); "
        "print(json.dumps([rc, sorted(m for m in sys.modules if m.startswith('gridform.cli.'))]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    rc, mods = json.loads(out.stdout.strip().splitlines()[-1])
    assert rc == 0
    # _exit: the exit codes, _options: the shared options (neither is a subcommand)
    assert mods == ["gridform.cli._exit", "gridform.cli._options", "gridform.cli._transition"]


def test_help_of_a_command_is_the_same_from_its_own_parser(
    capsys: pytest.CaptureFixture[str],
) -> None:
    texts = []
    for parser in (build_parser("solve"), build_parser()):
        with pytest.raises(SystemExit):
            parser.parse_args(["solve", "--help"])
        texts.append(capsys.readouterr().out)
    assert texts[0] == texts[1]
    assert "--tswap-instance" in texts[0]


def test_an_unknown_command_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["no-such-command"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'no-such-command'" in err
    assert all(name in err for name in ("solve", "view", "ros-demo"))


def test_entry_runs_main_on_argv_and_freezes_the_heap(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    frozen = []
    # record the freeze instead of freezing the test process's objects for good
    monkeypatch.setattr(gridform.cli.gc, "freeze", lambda: frozen.append(True))
    monkeypatch.setattr(sys, "argv", ["gridform", "solve", "--map", "x.map"])
    assert entry() == 2  # bad input (no --scen): main's code comes back
    assert frozen == [True]
    assert "give --map MAP --scen SCEN" in capsys.readouterr().err


def test_python_m_gridform_writes_the_plan_and_exits_0(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    cmd = [sys.executable, "-m", "gridform", "solve", "--tswap-instance"]
    cmd += [str(DATA / "random-32-32-20_30agents_1.txt"), "--out", str(out), "--quiet"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "valid: yes"
    assert json.loads(out.read_text())["format"] == "gridform/plan@2"
