"""Decoding input files safely: one place for the checks every reader needs.

Design. A reader of untrusted files must turn *every* malformed input into a
:class:`~gridform.exceptions.FileFormatError` naming the file: a directory where a
file is wanted, bytes that are not UTF-8, JSON nested deeper than any gridform
format (``json`` would raise :class:`RecursionError`), integers beyond what an
``int64`` array holds (numpy would raise :class:`OverflowError`). The readers of
``io/``, ``grid.py`` (formations) and ``world/`` (maps, scenarios) call these
helpers; the checks of API *arguments* live elsewhere.

Examples
--------
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "deep.json"
>>> _ = p.write_text("[" * 200 + "]" * 200)
>>> load_json_file(p)
Traceback (most recent call last):
...
gridform.exceptions.FileFormatError: ...deep.json: JSON nested 200 deep; ... at most 64
>>> is_int(10**30), is_int(3), is_int(True)
(False, True, False)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ._checks import INT_LIMIT, is_integer
from .exceptions import FileFormatError
from .limits import check_memory, format_size

__all__ = [
    "INT_LIMIT",
    "JSON_BYTES_PER_BYTE",
    "MAX_DEPTH",
    "NPY_MAGIC",
    "check_input_file",
    "is_int",
    "json_depth",
    "load_json_file",
    "load_npy_bytes",
    "loads_json",
    "read_input_bytes",
    "read_input_text",
]

#: the deepest nesting of lists and objects any gridform JSON file needs (plan@1: 4)
MAX_DEPTH = 64
#: peak bytes of parsing JSON, per byte of the file (its bytes, its text and the
#: Python objects): measured 6.5 for flat integer lists, 14.7 for an instance of 10^6
#: agents, 22.1 for lists of empty lists or objects (the worst case), rounded up
JSON_BYTES_PER_BYTE = 24
#: the first bytes of every ``.npy`` file
NPY_MAGIC = b"\x93NUMPY"


def is_int(value: Any) -> bool:
    """Whether ``value`` is an integer (not a bool) that an int64 array holds safely.

    :func:`gridform._checks.is_integer` with the files' bound :data:`INT_LIMIT`.
    """
    return is_integer(value, limit=INT_LIMIT)


def check_input_file(path: str | Path, what: str | None = None) -> Path:
    """``path`` as a :class:`~pathlib.Path` if it is an existing regular file.

    Raises
    ------
    FileFormatError
        ``path`` does not exist ("no such file"), is a directory, or is not a regular
        file; the message starts with ``what`` (e.g. an option name) when given.

    Examples
    --------
    >>> import tempfile
    >>> check_input_file(tempfile.gettempdir(), "--scen")
    Traceback (most recent call last):
    ...
    gridform.exceptions.FileFormatError: --scen ...: is a directory, not a file
    """
    p = Path(path)
    label = f"{what} {str(p)!r}" if what else str(p)
    if p.is_dir():
        raise FileFormatError(f"{label}: is a directory, not a file")
    if not p.exists():
        raise FileFormatError(f"{label}: no such file")
    if not p.is_file():
        raise FileFormatError(f"{label}: not a regular file")
    return p


def read_input_bytes(path: str | Path) -> bytes:
    """The bytes of an input file; a directory is a :class:`FileFormatError`.

    Raises
    ------
    FileFormatError
        ``path`` is a directory (or not a regular file).
    OSError
        The file does not exist or cannot be read (``FileNotFoundError``, ...).
    """
    p = Path(path)
    if p.exists():
        check_input_file(p)
    return p.read_bytes()


def read_input_text(path: str | Path) -> str:
    """The text of a UTF-8 input file (a leading byte-order mark is dropped).

    Raises
    ------
    FileFormatError
        A directory, or bytes that are not UTF-8 (the message gives the offset).
    OSError
        The file does not exist or cannot be read.
    """
    data = read_input_bytes(path)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FileFormatError(
            f"{path}: not a UTF-8 text file (byte {exc.start}: {exc.reason})"
        ) from None


def json_depth(text: str | bytes, *, chunk: int = 1 << 20) -> int:
    """The deepest nesting of ``[`` / ``{`` in JSON text, strings skipped (vectorised).

    The text is scanned ``chunk`` bytes at a time (the quote parity and the depth
    carried over), so a large plan file costs a few MB, not eight bytes per byte.

    Examples
    --------
    >>> json_depth('{"a": [[1, 2], "[[["]}')
    3
    >>> json_depth("[" * 10 + "]" * 10, chunk=3)
    10
    """
    raw = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    raw = raw.replace(b"\\\\", b"").replace(b'\\"', b"")
    kind = np.zeros(256, dtype=np.int8)  # 1 quote, 2 opening, 3 closing bracket
    kind[ord('"')] = 1
    kind[[ord("["), ord("{")]] = 2
    kind[[ord("]"), ord("}")]] = 3
    deepest, depth, quotes = 0, 0, 0
    for start in range(0, len(raw), chunk):
        a = np.frombuffer(raw, dtype=np.uint8, count=min(chunk, len(raw) - start), offset=start)
        k = kind[a]
        k = k[k != 0]  # only quotes and brackets matter
        if k.size == 0:
            continue
        q = np.cumsum(k == 1, dtype=np.int64) + quotes
        outside = (q % 2) == 0
        step = np.where(outside, np.where(k == 2, 1, np.where(k == 3, -1, 0)), 0)
        levels = np.cumsum(step) + depth
        deepest = max(deepest, int(levels.max()))
        depth, quotes = int(levels[-1]), int(q[-1])
    return deepest


def loads_json(text: str | bytes, source: str) -> Any:
    """Parse JSON text; every failure is a :class:`FileFormatError` naming ``source``.

    Raises
    ------
    FileFormatError
        Not UTF-8, not valid JSON (line and column given), or nested deeper than
        :data:`MAX_DEPTH`.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise FileFormatError(
                f"{source}: not a UTF-8 text file (byte {exc.start}: {exc.reason})"
            ) from None
    depth = json_depth(text)
    if depth > MAX_DEPTH:
        raise FileFormatError(
            f"{source}: JSON nested {depth} deep; gridform files nest at most {MAX_DEPTH}"
        )
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            f"{source}: not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except (RecursionError, ValueError) as exc:  # ValueError: e.g. an int of 10^5 digits
        raise FileFormatError(f"{source}: not valid JSON: {exc}") from None


def load_json_file(path: str | Path) -> Any:
    """Read and parse a JSON input file (see :func:`loads_json`).

    A file whose parsing would need more memory than the limit (its size times
    :data:`JSON_BYTES_PER_BYTE`) is refused before it is read.

    Raises
    ------
    FileFormatError
        A directory, not UTF-8, not JSON, too deep.
    ResourceLimitError
        The file is too large to parse within the memory limit.
    OSError
        The file cannot be read.
    """
    p = Path(path)
    if p.is_file():
        size = p.stat().st_size
        what = f"{path}: parsing {format_size(size)} of JSON"
        check_memory(JSON_BYTES_PER_BYTE * size, what=what)
    return loads_json(read_input_bytes(p), str(path))


def load_npy_bytes(data: bytes, source: str) -> np.ndarray:
    """The array in the bytes of a ``.npy`` file: numbers only, no pickled objects.

    The header is read first and the array's size compared with the bytes there
    are, so a header claiming a huge shape is refused before anything is allocated.

    Raises
    ------
    FileFormatError
        No ``.npy`` magic, a malformed header, an object (pickle) or non-numeric
        dtype, or fewer data bytes than the header's shape needs.

    Examples
    --------
    >>> import io
    >>> buf = io.BytesIO(); np.save(buf, np.eye(2, dtype=bool))
    >>> load_npy_bytes(buf.getvalue(), "f.npy").tolist()
    [[True, False], [False, True]]
    >>> load_npy_bytes(b"[[1, 2]]", "f.npy")
    Traceback (most recent call last):
    ...
    gridform.exceptions.FileFormatError: f.npy: not a .npy file (no numpy magic bytes)
    """
    import io

    from numpy.lib import format as npformat

    if not data.startswith(NPY_MAGIC):
        raise FileFormatError(f"{source}: not a .npy file (no numpy magic bytes)")
    fh = io.BytesIO(data)
    try:
        version = npformat.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = npformat.read_array_header_1_0(fh)
        else:
            shape, fortran, dtype = npformat.read_array_header_2_0(fh)
    except Exception as exc:  # numpy parses the header with ast: SyntaxError, TokenError, ...
        first = (str(exc).splitlines() or [""])[0][:120]
        raise FileFormatError(f"{source}: malformed .npy header: {first}") from None
    if dtype.hasobject or dtype.kind not in "biuf":
        raise FileFormatError(
            f"{source}: holds {dtype} data; only boolean, integer and float arrays are read"
        )
    count = int(np.prod(shape, dtype=object))
    available = len(data) - fh.tell()
    if count * dtype.itemsize != available:
        raise FileFormatError(
            f"{source}: the header's shape {shape} needs {count * dtype.itemsize} data bytes, "
            f"the file has {available}"
        )
    arr = np.frombuffer(data, dtype=dtype, count=count, offset=fh.tell())
    return arr.reshape(shape, order="F" if fortran else "C").copy()
