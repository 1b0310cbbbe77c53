"""Writing a run's files: ``trajectory.csv``, ``metrics.json``, ``scenario.toml``, figures.

:func:`check_out_dir` tells, without creating anything, whether an output folder can be
written at all, so that the CLI can refuse a bad ``--out`` before a long simulation.
"""

from __future__ import annotations

import json
import os
import secrets
import stat
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..scenarios.scenario import resolved_tables, to_toml
from .metrics import compute_metrics

OUTPUT_FILES = ("trajectory.csv", "metrics.json", "scenario.toml")
"""The files of every run (figures are ``*.png`` beside them)."""

_KEY = "--out"


# ----------------------------------------------------------------------------- checks


def _bad(out_dir: str, problem: str) -> ConfigError:
    return ConfigError(out_dir, _KEY, problem)


def _probe(folder: str, out_dir: str) -> None:
    """Create and remove a folder in ``folder``: the only sure test that it is writable
    (``os.access`` says yes to root on a read-only file system or under ``/proc``)."""
    if not os.access(folder, os.W_OK | os.X_OK):
        raise _bad(out_dir, f"cannot create files in {folder}: permission denied")
    probe = os.path.join(folder, f".rotorlab-probe-{secrets.token_hex(4)}")
    try:
        os.mkdir(probe)
        os.rmdir(probe)
    except OSError as e:
        raise _bad(out_dir, f"cannot create files in {folder}: {e.strerror or e}") from None


def check_out_dir(out_dir: str) -> str:
    """Check that the output folder ``out_dir`` can be written and return its absolute path,
    creating nothing. A :class:`ConfigError` naming ``out_dir`` and ``--out`` otherwise: an
    existing file, a path under a file, a parent that cannot be written, a name too long,
    or a folder where a run's file should go (``trajectory.csv`` as a folder, say)."""
    if not out_dir or not str(out_dir).strip():
        raise _bad(out_dir, "the output folder's name is empty")
    target = os.path.realpath(out_dir)
    parent, name = os.path.split(target)
    if not name:
        raise _bad(out_dir, "the root folder cannot be an output folder")
    try:
        name_max = os.pathconf(_existing_ancestor(parent), "PC_NAME_MAX")
        path_max = os.pathconf(_existing_ancestor(parent), "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    longest = max(len(n) for n in OUTPUT_FILES)
    if len(os.fsencode(target)) + longest + 1 >= path_max:
        raise _bad(out_dir, f"the path is too long (at most {path_max - longest - 2} bytes)")
    for part in target.split(os.sep):
        if len(os.fsencode(part)) > name_max:
            raise _bad(out_dir, f"a folder name in the path is too long (at most "
                       f"{name_max} bytes)")
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        raise _bad(out_dir, f"{_first_non_folder(target)} is a file, not a folder") from None
    except OSError as e:
        raise _bad(out_dir, f"cannot look at it: {e.strerror or e}") from None
    if st is None:
        ancestor = _existing_ancestor(parent)
        if not os.path.isdir(ancestor):
            raise _bad(out_dir, f"{ancestor} is a file, not a folder")
        _probe(ancestor, out_dir)
        return target
    if not stat.S_ISDIR(st.st_mode):
        raise _bad(out_dir, "exists and is a file, not a folder")
    for f in OUTPUT_FILES:
        path = os.path.join(target, f)
        if os.path.lexists(path) and not (os.path.isfile(path) and not os.path.islink(path)):
            kind = "a folder" if os.path.isdir(path) else "not a plain file"
            raise _bad(out_dir, f"{f} in it is {kind}, not a run's file")
    _probe(target, out_dir)
    return target


def _existing_ancestor(path: str) -> str:
    while path and not os.path.lexists(path):
        up = os.path.dirname(path)
        if up == path:
            break
        path = up
    return path or os.sep


def _first_non_folder(path: str) -> str:
    """The first component of ``path`` that exists and is not a folder."""
    parts = path.split(os.sep)
    for i in range(1, len(parts) + 1):
        p = os.sep.join(parts[:i]) or os.sep
        if os.path.lexists(p) and not os.path.isdir(p):
            return p
    return path


# ----------------------------------------------------------------------------- writing


def write_outputs(result: Any, out_dir: str, plots: bool = True) -> list[str]:
    """Write every output file of ``result`` into ``out_dir`` (created); returns the paths.

    Raises :class:`ConfigError` (naming ``out_dir`` and ``--out``) when the folder cannot be
    written."""
    check_out_dir(out_dir)
    try:
        os.makedirs(out_dir, exist_ok=True)
        return _write_files(result, out_dir, plots)
    except OSError as e:  # a full disk, a folder removed under us, ...
        raise _bad(out_dir, f"cannot write the files: {e.strerror or e}") from None


def _write_files(result: Any, out_dir: str, plots: bool) -> list[str]:
    """Write the files of ``result`` into the existing folder ``out_dir``."""
    names, table = result.columns()
    csv_path = os.path.join(out_dir, "trajectory.csv")
    np.savetxt(csv_path, table, delimiter=",", header=",".join(names), comments="",
               fmt="%.10g")
    metrics = compute_metrics(result)
    metrics_path = os.path.join(out_dir, "metrics.json")
    with open(metrics_path, "w", encoding="utf-8") as f:
        json.dump(_finite(metrics), f, indent=2, allow_nan=False, default=_json_default)
        f.write("\n")
    toml_path = os.path.join(out_dir, "scenario.toml")
    with open(toml_path, "w", encoding="utf-8") as f:
        f.write("# The fully resolved scenario of this run: `rotorlab run scenario.toml` "
                "repeats it.\n")
        f.write(to_toml(resolved_tables(result.scenario)) + "\n")
    paths = [csv_path, metrics_path, toml_path]
    if plots and len(result.t) > 1:
        from .plots import write_figures

        paths += write_figures(result, out_dir)
    return paths


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"cannot write {o!r} to JSON")


def _finite(o: Any) -> Any:
    """JSON has no NaN: a non-finite figure (a diverged run) is written as null."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_finite(v) for v in o]
    if isinstance(o, float) and not np.isfinite(o):
        return None
    return o
