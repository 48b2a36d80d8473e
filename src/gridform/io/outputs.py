"""Output files: checked before any work starts, written atomically.

Design. Every file gridform writes goes through :func:`atomic_output`: the data is
written to a temporary file in the destination's folder (same suffix, so writers
that pick their format by suffix still do), then moved into place with
:func:`os.replace`. An error or a Ctrl-C therefore leaves either the complete
file or nothing (never half a plan, never a 0-byte ``run.gif``). An existing
file is never replaced unless ``overwrite=True`` (``--force``).

The command line checks all of a command's outputs up front with
:func:`check_outputs` (and :func:`check_output_folder` for ``--out DIR``
commands): each folder exists and is writable, the outputs are distinct from
each other and from the inputs, none exists unless ``--force``, and each suffix
is one the output's format has (``--png b.svg`` is refused, not written as PNG
bytes under an SVG name). Only then does planning or simulating start.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_text_atomic(d / "a.txt", "hello\\n")
PosixPath('...a.txt')
>>> check_outputs([("--png", d / "b.svg", (".png",))])
Traceback (most recent call last):
...
gridform.exceptions.InvalidInputError: --png ...b.svg: the suffix '.svg' is not one of '.png'
>>> check_outputs([("--out", d / "a.txt", ())])
Traceback (most recent call last):
...
gridform.exceptions.InvalidInputError: --out ...a.txt already exists; pass --force to replace it
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from ..exceptions import InvalidInputError

__all__ = [
    "atomic_output",
    "check_output_folder",
    "check_outputs",
    "exists_error",
    "write_bytes_atomic",
    "write_text_atomic",
]

#: (option, path or None, allowed suffixes; empty = any)
OutputSpec = tuple[str, "str | Path | None", Sequence[str]]


def exists_error(path: str | Path) -> InvalidInputError:
    """The error for an output that exists and may not be replaced.

    Parameters
    ----------
    path : str or Path
        The existing output.
    """
    return InvalidInputError(
        f"{path} already exists; pass overwrite=True (--force on the command line) to replace it"
    )


def _new_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextmanager
def atomic_output(path: str | Path, *, overwrite: bool = False) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to; moved into place on success.

    The temporary file is in the same folder, named ``.NAME.<random>.tmp.SUFFIX``
    (it keeps ``path``'s suffix, so ``savefig`` and image writers choose the same
    format). It does not exist when the block starts. If the block raises
    (also ``KeyboardInterrupt``), the temporary file is removed and ``path`` is
    untouched.

    Parameters
    ----------
    path : str or Path
        The output file.
    overwrite : bool
        Replace ``path`` if it exists (else that is an error).

    Raises
    ------
    InvalidInputError
        ``path`` exists (before or after the block) and ``overwrite`` is false,
        or its folder does not exist.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_output(d / "x.txt") as tmp:
    ...     _ = tmp.write_text("done")
    >>> (d / "x.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('done', ['x.txt'])
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise exists_error(path)
    folder = path.parent
    if not folder.is_dir():
        raise InvalidInputError(f"{path}: the folder {str(folder)!r} does not exist")
    # os.urandom, as secrets.token_hex uses (importing secrets, with hashlib and
    # random, took 3-5 ms of ``import gridform``)
    tmp = folder / f".{path.name}.{os.urandom(6).hex()}.tmp{path.suffix}"
    try:
        yield tmp
        if not tmp.exists():
            raise InvalidInputError(f"{path}: the writer produced no file")
        os.chmod(tmp, _new_mode())
        if not overwrite and path.exists():
            raise exists_error(path)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(
    path: str | Path, text: str, *, overwrite: bool = False, newline: str | None = "\n"
) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return ``path``.

    Parameters
    ----------
    path : str or Path
        The output file.
    text : str
        Its content.
    overwrite : bool
        Replace ``path`` if it exists.
    newline : str or None
        Line endings as for ``open`` (default ``"\\n"`` on every platform).
    """
    with atomic_output(path, overwrite=overwrite) as tmp:
        with tmp.open("x", encoding="utf-8", newline=newline) as fh:
            fh.write(text)
    return Path(path)


def write_bytes_atomic(path: str | Path, data: bytes, *, overwrite: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; return ``path``.

    Parameters
    ----------
    path : str or Path
        The output file.
    data : bytes
        Its content.
    overwrite : bool
        Replace ``path`` if it exists.
    """
    with atomic_output(path, overwrite=overwrite) as tmp:
        with tmp.open("xb") as fh:
            fh.write(data)
    return Path(path)


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _writable_folder(folder: Path, label: str) -> None:
    if not folder.is_dir():
        raise InvalidInputError(f"{label}: the folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidInputError(f"{label}: the folder {str(folder)!r} is not writable")


def check_outputs(
    outputs: Iterable[OutputSpec],
    *,
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
) -> list[Path]:
    """Check a command's output files before any work starts; return them as paths.

    Parameters
    ----------
    outputs : iterable of (option, path or None, suffixes)
        Each output: the option that names it (for messages), its path (``None``:
        not asked for, skipped) and the suffixes its format allows (empty: any).
    inputs : iterable of paths
        The command's input files; no output may be one of them.
    force : bool
        Existing outputs may be replaced.

    Raises
    ------
    InvalidInputError
        A suffix the format does not have, an output that is a directory, whose
        folder does not exist or is not writable, that exists (without
        ``force``), that is an input, or that another option names too.
    """
    seen: list[tuple[str, Path]] = []
    ins = [Path(p) for p in inputs if p is not None]
    for option, raw, suffixes in outputs:
        if raw is None or raw == "":
            continue
        path = Path(raw)
        label = f"{option} {path}"
        if suffixes and path.suffix.lower() not in suffixes:
            allowed = ", ".join(repr(s) for s in suffixes)
            raise InvalidInputError(
                f"{label}: the suffix {path.suffix or '(none)'!r} is not one of {allowed}"
            )
        if path.is_dir():
            raise InvalidInputError(f"{label} is a directory; give a file name")
        _writable_folder(path.parent, label)
        for other, p in seen:
            if _same(p, path):
                raise InvalidInputError(f"{option} and {other} name the same file {str(path)!r}")
        for p in ins:
            if _same(p, path):
                raise InvalidInputError(f"{label} is an input file; give another name")
        if path.exists() and not force:
            raise InvalidInputError(f"{label} already exists; pass --force to replace it")
        seen.append((option, path))
    return [p for _, p in seen]


def check_output_folder(
    folder: str | Path, names: Iterable[str], *, option: str = "--out", force: bool = False
) -> Path:
    """Check an output folder and the files a command will write into it.

    The folder may not exist yet (it is created later, with its parents): then
    its nearest existing ancestor must be a writable folder. Existing files among
    ``names`` are refused unless ``force``.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    names : iterable of str
        The files the command writes into it.
    option : str
        The option's name, for the messages.
    force : bool
        Existing files among ``names`` may be replaced.

    Raises
    ------
    InvalidInputError
        ``folder`` is a file, cannot be created or written, or holds one of
        ``names`` (without ``force``).
    """
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{option} {out} is a file, not a folder")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise InvalidInputError(f"{option} {out}: {str(probe)!r} is a file, not a folder")
    _writable_folder(probe, f"{option} {out}")
    if not force:
        for name in names:
            if (out / name).exists():
                raise InvalidInputError(
                    f"{option}: output {str(out / name)!r} exists; pass --force to overwrite it"
                )
    return out
