"""Tables of named columns (e.g. ``SimResult.columns()``) in the file formats people load
elsewhere: ``write_table`` writes one, ``read_table`` reads it back.

Every format keeps the ``float64`` values exactly: a table read back equals the one written,
bit for bit, infinities and ``-0.0`` included; NaN stays NaN (CSV writes every NaN as
``nan``, without its sign or payload bits; the binary formats keep those too).

``csv``
    A header line of the names, then one line per row, comma-separated; each number as
    Python's ``repr`` of the float, the shortest decimal text that reads back as the same
    double (``nan``, ``inf``, ``-inf`` for the non-finite values).
``npz``
    NumPy's zip of ``.npy`` arrays (``numpy.load``), one 1-D array per column keyed by the
    column's name, in the table's order.
``mat``
    MATLAB (``scipy.io.savemat``, level 5), one ``n x 1`` double variable per column named
    by ``matlab_names`` (valid MATLAB identifiers), and the cell array ``column_names`` of
    the original names in the table's order.
``parquet``
    Apache Parquet (``pyarrow``, the optional ``pandas`` extra), one ``double`` column per
    name.
"""

from __future__ import annotations

import os
import re
import warnings
import zipfile
from typing import Sequence

import numpy as np

FORMATS: tuple[str, ...] = ("csv", "npz", "mat", "parquet")
"""The formats of ``write_table``, each also the written file's suffix."""

MATLAB_COLUMN_NAMES = "column_names"
"""The variable of a ``.mat`` table holding the original column names (a cell array)."""

MATLAB_NAME_MAX = 63
"""MATLAB's ``namelengthmax``."""

_MATLAB_KEYWORDS = frozenset((
    "break", "case", "catch", "classdef", "continue", "else", "elseif", "end", "for",
    "function", "global", "if", "otherwise", "parfor", "persistent", "return", "spmd",
    "switch", "try", "while"))

_PARQUET_MISSING = "parquet needs pyarrow: pip install 'rotorlab[pandas]'"


def matlab_names(names: Sequence[str]) -> list[str]:
    """The MATLAB variable name of each column name, in order:

    1. every character other than an ASCII letter, digit or ``_`` becomes ``_``;
    2. a name that does not start with a letter gets the prefix ``c_`` (``"1a"`` ->
       ``"c_1a"``, ``"_a"`` -> ``"c__a"``);
    3. a MATLAB keyword gets the suffix ``_`` (``"end"`` -> ``"end_"``);
    4. the name is cut to ``MATLAB_NAME_MAX`` (63) characters;
    5. a name already taken (by an earlier column or by ``MATLAB_COLUMN_NAMES``) gets the
       suffix ``_2``, ``_3``, ... (the first free one; cut before the suffix to stay within
       63 characters).

    Names that are valid MATLAB identifiers already, as all of rotorlab's columns are,
    stay as they are.
    """
    out: list[str] = []
    taken = {MATLAB_COLUMN_NAMES}
    for name in names:
        v = re.sub(r"[^A-Za-z0-9_]", "_", name)
        if not re.match(r"[A-Za-z]", v):
            v = "c_" + v
        if v in _MATLAB_KEYWORDS:
            v += "_"
        v = v[:MATLAB_NAME_MAX]
        base, i = v, 1
        while v in taken:
            i += 1
            suffix = f"_{i}"
            v = base[:MATLAB_NAME_MAX - len(suffix)] + suffix
        taken.add(v)
        out.append(v)
    return out


def _checked(names: Sequence[str], table: np.ndarray) -> tuple[list[str], np.ndarray]:
    names = [str(n) for n in names]
    a = np.asarray(table, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != len(names):
        raise ValueError(f"table must have shape (rows, {len(names)}) for {len(names)} names, "
                         f"got {a.shape}")
    if not names:
        raise ValueError("a table needs at least one column")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"column names must be unique; repeated: {', '.join(dup)}")
    for n in names:
        if not n or any(c in n for c in ",\r\n\"") or n != n.strip():
            raise ValueError(f"column name {n!r} is empty or holds a comma, quote, newline or "
                             "surrounding space")
    return names, a


def write_table(names: Sequence[str], table: np.ndarray, path_without_suffix: str | os.PathLike,
                fmt: str) -> str:
    """Write the table ``table`` (``(rows, len(names))``, converted to ``float64``) with
    column names ``names`` to ``path_without_suffix`` + ``"." + fmt`` (``fmt`` one of
    ``FORMATS``; the folder must exist); returns the path written.

    Raises ``ValueError`` for an unknown format, a table of the wrong shape, or names that
    are repeated, empty or hold a comma, quote or newline; ``ImportError`` (one line naming
    the extra to install) for ``parquet`` without pyarrow.
    """
    if fmt not in FORMATS:
        raise ValueError(f"unknown table format {fmt!r}; choose one of {', '.join(FORMATS)}")
    names, a = _checked(names, table)
    path = f"{os.fspath(path_without_suffix)}.{fmt}"
    if fmt == "csv":
        with open(path, "w", newline="\n") as f:
            f.write(",".join(names) + "\n")
            line = ",".join(["%r"] * len(names)) + "\n"
            for row in a.tolist():
                f.write(line % tuple(row))
    elif fmt == "npz":
        # written like numpy.savez (one stored .npy per column), without savez's keyword
        # arguments, which a column named "file" or "allow_pickle" would collide with
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as z:
            for j, n in enumerate(names):
                with z.open(f"{n}.npy", "w", force_zip64=True) as f:
                    np.lib.format.write_array(f, np.ascontiguousarray(a[:, j]),
                                              allow_pickle=False)
    elif fmt == "mat":
        from scipy.io import savemat

        mdict: dict[str, object] = {v: a[:, j].reshape(-1, 1)
                                    for j, v in enumerate(matlab_names(names))}
        mdict[MATLAB_COLUMN_NAMES] = np.array(names, dtype=object).reshape(-1, 1)
        savemat(path, mdict, format="5", oned_as="column")
    else:
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as e:
            raise ImportError(_PARQUET_MISSING) from e
        pq.write_table(pa.table({n: np.ascontiguousarray(a[:, j])
                                 for j, n in enumerate(names)}), path)
    return path


def read_table(path: str | os.PathLike) -> tuple[list[str], np.ndarray]:
    """``(names, table)`` of a file written by ``write_table``, the format from its suffix;
    ``table`` is ``float64`` of shape ``(rows, len(names))``."""
    path = os.fspath(path)
    fmt = os.path.splitext(path)[1].lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"{path}: unknown table format {fmt!r}; expected a suffix of "
                         f"{', '.join(FORMATS)}")
    if fmt == "csv":
        with open(path) as f:
            names = f.readline().rstrip("\n").split(",")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)   # "no data": a table of 0 rows
                data = np.loadtxt(f, delimiter=",", dtype=np.float64, ndmin=2)
        return names, data.reshape(-1, len(names))
    if fmt == "npz":
        with np.load(path, allow_pickle=False) as z:
            names = list(z.files)
            cols = [z[n] for n in names]
    elif fmt == "mat":
        from scipy.io import loadmat

        m = loadmat(path)
        names = [str(np.asarray(c).ravel()[0]) for c in m[MATLAB_COLUMN_NAMES].ravel()]
        cols = [np.asarray(m[v], dtype=np.float64).ravel() for v in matlab_names(names)]
    else:
        try:
            import pyarrow.parquet as pq
        except ImportError as e:
            raise ImportError(_PARQUET_MISSING) from e
        t = pq.read_table(path)
        names = list(t.column_names)
        cols = [t.column(j).to_numpy() for j in range(t.num_columns)]
    rows = len(cols[0]) if cols else 0
    table = np.empty((rows, len(names)))
    for j, c in enumerate(cols):
        table[:, j] = c
    return names, table
