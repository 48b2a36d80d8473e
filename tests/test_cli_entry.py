"""The console script's entry module (src/_gridform_entry.py): Ctrl-C while it imports."""

from __future__ import annotations

import importlib.metadata
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import _gridform_entry
import gridform.cli

#: what the console script runs, plus a line on stdout when ``import gridform``
#: starts (an audit hook: it fires inside main's import, so from the moment the
#: parent reads the line every Ctrl-C must be one line and exit 130)
_CHILD = """\
import sys
def ready(event, args, said=[]):
    if event == "import" and args[0] == "gridform" and not said:
        said.append(1)
        sys.stdout.write("ready\\n")
        sys.stdout.flush()
sys.addaudithook(ready)
from _gridform_entry import main
sys.exit(main())
"""
#: a command that runs for minutes unless interrupted
_LONG = ["verify", "--trials", "100000", "--agents", "5..30", "--workers", "1", "-q"]


def _default_sigint() -> None:
    """In the child: SIGINT as a terminal's process has it (see test_cli_limits.py)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_the_console_script_runs_the_entry_module() -> None:
    scripts = importlib.metadata.entry_points(group="console_scripts")
    (script,) = [ep for ep in scripts if ep.name == "gridform"]
    assert script.value == "_gridform_entry:main"
    assert _gridform_entry.EXIT_INTERRUPTED == gridform.cli.EXIT_INTERRUPTED == 130


def test_importing_the_entry_module_imports_no_package_code() -> None:
    code = "import sys, _gridform_entry; print(sorted(m for m in sys.modules if 'gridform' in m))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['_gridform_entry']"


def test_the_entry_module_runs_the_command(tmp_path: Path) -> None:
    argv = ["transition", "--agents", "3", "--from", "v", "--to", "line", "--quiet"]
    code = "import sys; from _gridform_entry import main; sys.exit(main())"
    out = subprocess.run(
        [sys.executable, "-c", code, *argv], cwd=tmp_path, capture_output=True, text=True
    )
    assert (out.returncode, out.stdout, out.stderr) == (0, "", "")
    bad = subprocess.run(
        [sys.executable, "-c", code, "transition", "--agents", "0", "--from", "v", "--to", "line"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2
    assert bad.stderr == "gridform transition: error: --agents must be a positive integer, got 0\n"


@pytest.mark.parametrize("delay", [0.0, 0.02, 0.05, 0.1, 0.2, 0.4])
def test_sigint_while_gridform_is_imported_is_one_line_and_130(tmp_path: Path, delay: float):
    """SIGINT at several points of the start (the import of gridform takes ~0.3 s).

    The early delays land in ``import gridform`` (which printed a KeyboardInterrupt
    traceback before the entry module existed), the later ones in the subcommands'
    imports or the command itself; every one must end in one line and exit 130.
    """
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD, *_LONG],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, preexec_fn=_default_sigint,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline() == "ready\n"  # main() has begun importing gridform
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGINT)
        _out, err = proc.communicate(timeout=30)
    finally:  # never leave it running
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert lines in (["gridform: error: interrupted"], ["gridform verify: error: interrupted"]), err


class _InterruptedImport:
    """A stand-in for ``gridform.cli`` whose import is interrupted as numpy's can be:
    the SIGINT arrives, and the extension turns the KeyboardInterrupt into an
    ImportError."""

    def __getattr__(self, name: str):
        try:
            signal.raise_signal(signal.SIGINT)
            time.sleep(5)  # the handler raises KeyboardInterrupt before this ends
        except KeyboardInterrupt:
            raise ImportError("PyCapsule_Import could not import module 'datetime'") from None
        raise AssertionError("SIGINT was not delivered")


def test_an_import_error_of_an_interrupted_import_is_the_interrupt(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # as a terminal has it
    try:
        monkeypatch.setitem(sys.modules, "gridform.cli", _InterruptedImport())
        assert _gridform_entry.main() == 130
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    finally:
        signal.signal(signal.SIGINT, previous)
    assert capsys.readouterr().err == "gridform: error: interrupted\n"


def test_an_import_error_without_an_interrupt_is_not_hidden(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    class Broken:
        def __getattr__(self, name: str):
            raise ImportError("a broken installation")

    monkeypatch.setitem(sys.modules, "gridform.cli", Broken())
    with pytest.raises(ImportError, match="a broken installation"):
        _gridform_entry.main()
