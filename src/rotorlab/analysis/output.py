"""Writing a run's files: ``trajectory.csv`` (and, with sensors, ``measured.csv``: what the
controller saw), ``metrics.json``, ``scenario.toml``, figures.

A run's files are one set, replaced as a whole: they are written into a temporary folder
beside the output folder (``.NAME.tmp-XXXXXXXX`` in the same parent), which then takes the
output folder's place, so that a run killed at any moment leaves either the previous
complete set or the new one, and a run without figures leaves no figures of an earlier run.
A lock file beside the folder (``.NAME.lock``) keeps two runs writing into the same folder
from interleaving: the second waits for the first.

An output folder that holds anything rotorlab did not write is refused rather than
replaced. :func:`check_out_dir` tells, without creating anything, whether a folder can be
written at all, so that the CLI can refuse a bad ``--out`` before a long simulation.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import importlib.util
import json
import os
import re
import secrets
import shutil
import stat
import time
from typing import Any, Callable, Iterator, Sequence

import numpy as np

try:
    import fcntl
except ImportError:  # not a POSIX system: writes are not locked against each other
    fcntl = None  # type: ignore[assignment]

from ..errors import ConfigError
from ..scenarios.scenario import resolved_tables, to_toml
from .formats import FORMATS, write_table
from .metrics import compute_metrics

OUTPUT_FILES = ("trajectory.csv", "metrics.json", "scenario.toml")
"""The files of every run (figures are ``*.png`` beside them)."""

TABLE_FILES = tuple(f"trajectory.{fmt}" for fmt in FORMATS)
"""The trajectory in each format ``--formats`` can ask for: a run's own files too, so that a
later run into the folder, in whatever formats, replaces them with the rest."""

MEASURED_FILES = tuple(f"measured.{fmt}" for fmt in FORMATS)
"""What the controller saw, in each format, beside the trajectory of a run with sensors
(``SimResult.measured_columns``)."""

STUDY_FILES = (("summary.json", "comparison.csv", "comparison.md")
               + tuple(f"vehicles.{fmt}" for fmt in FORMATS))
"""The files of a Monte Carlo or sweep folder (``rotorlab.studies``; figures are ``*.png``
beside them)."""

DERIVED_FILES = ("animation.gif", "animation.mp4", "report.html")
"""Files that ``rotorlab animate`` and ``rotorlab report`` add to a run's folder; a run
into the folder replaces them with the rest."""

LOCK_TIMEOUT = 600.0
"""Seconds a run waits for another run writing into the same folder before it gives up."""

_KEY = "--out"
_SUFFIX_LEN = len(".old-") + 8  # what the temporary and aside names add to the folder's
_TEMP = re.compile(r"\.(?P<name>.+)\.(?P<kind>tmp|old)-[0-9a-f]{8}")


# ----------------------------------------------------------------------------- checks


def _is_output_file(entry: os.DirEntry[str]) -> bool:
    return ((entry.name in OUTPUT_FILES or entry.name in TABLE_FILES
             or entry.name in MEASURED_FILES
             or entry.name in DERIVED_FILES or entry.name in STUDY_FILES
             or entry.name.endswith(".png"))
            and entry.is_file(follow_symlinks=False))


@contextlib.contextmanager
def replacing(path: str, what: str) -> Iterator[str]:
    """The name of a temporary file beside ``path`` to write ``what`` (e.g. "the report")
    into; when the block ends without an error the file takes ``path``'s place (one
    rename: a reader sees the old file or the new one, never a part), else it is removed.
    An ``OSError`` is a ``ConfigError(path, "path", "cannot write WHAT: ...")``."""
    folder, base = os.path.split(os.path.abspath(path))
    stem, ext = os.path.splitext(base)
    tmp = os.path.join(folder, f".{stem}.tmp-{secrets.token_hex(4)}{ext}")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as e:
        raise ConfigError(path, "path", f"cannot write {what}: {e.strerror or e}") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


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
    """Check that the output folder ``out_dir`` can be written (created, or replaced as a
    whole) and return its absolute path, creating nothing. A :class:`ConfigError` naming
    ``out_dir`` and ``--out`` otherwise: an existing file, a path under a file, a parent
    that cannot be written, a name too long, or a folder holding anything but a run's
    files (``trajectory.csv`` as a folder, say)."""
    if not out_dir or not str(out_dir).strip():
        raise _bad(out_dir, "the output folder's name is empty")
    target = os.path.realpath(out_dir)  # a link to a folder: its target is replaced
    parent, name = os.path.split(target)
    if not name:
        raise _bad(out_dir, "the root folder cannot be an output folder")
    try:
        name_max = os.pathconf(_existing_ancestor(parent), "PC_NAME_MAX")
        path_max = os.pathconf(_existing_ancestor(parent), "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    if len(os.fsencode(name)) + _SUFFIX_LEN + 1 > name_max:
        raise _bad(out_dir, f"the folder's name is too long ({len(os.fsencode(name))} bytes; "
                   f"at most {name_max - _SUFFIX_LEN - 1})")
    if len(os.fsencode(target)) + _SUFFIX_LEN + 1 >= path_max:
        raise _bad(out_dir, f"the path is too long (at most {path_max - _SUFFIX_LEN - 2} "
                   "bytes)")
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
    try:
        with os.scandir(target) as it:
            for entry in it:
                if not _is_output_file(entry):
                    kind = ("a folder" if entry.is_dir(follow_symlinks=False) else
                            "a link" if entry.is_symlink() else "a file")
                    what = (f"is {kind}, not a run's file" if entry.name in OUTPUT_FILES
                            else f"is {kind} rotorlab did not write")
                    raise _bad(out_dir, f"{entry.name} in it {what}; a run replaces the "
                               "whole folder: give a new or empty folder, or remove it")
    except OSError as e:
        raise _bad(out_dir, f"cannot look into it: {e.strerror or e}") from None
    if not os.access(target, os.W_OK | os.X_OK):
        raise _bad(out_dir, "cannot replace its files: permission denied")
    _probe(parent, out_dir)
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


# ----------------------------------------------------------------------------- swap


def _rename_exchange() -> Callable[[str, str], None] | None:
    """Linux's ``renameat2(RENAME_EXCHANGE)``: swap two paths in one step, or ``None``."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                   ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2

    def exchange(a: str, b: str) -> None:
        if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) != 0:
            e = ctypes.get_errno()
            raise OSError(e, os.strerror(e), a, None, b)
    return exchange


_exchange = _rename_exchange()


def _unique(parent: str, name: str, kind: str) -> str:
    return os.path.join(parent, f".{name}.{kind}-{secrets.token_hex(4)}")


def _swap_in(new: str, target: str) -> None:
    """Put the folder ``new`` in the place of ``target`` and remove what was there.

    With ``renameat2(RENAME_EXCHANGE)`` the two swap in one step; without it (another
    system, a file system that lacks it) the old folder is renamed aside, the new one in,
    and the old one removed: a kill between the two renames leaves the old set aside,
    which the next write into the folder puts back (:func:`_recover`)."""
    parent, name = os.path.split(target)
    if not os.path.lexists(target):
        os.rename(new, target)
        return
    if _exchange is not None:
        try:
            _exchange(new, target)
        except OSError as e:
            if e.errno not in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP,
                               errno.EPERM):
                raise
        else:
            shutil.rmtree(new, ignore_errors=True)  # now the old set
            return
    old = _unique(parent, name, "old")
    os.rename(target, old)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _recover(parent: str, name: str) -> None:
    """Clean up after a run killed while writing into ``parent/name`` (call holding the
    lock): remove its temporary folders, and put an old set renamed aside back in place
    when the folder itself is missing."""
    target = os.path.join(parent, name)
    try:
        entries = [e.name for e in os.scandir(parent)]
    except OSError:
        return
    for entry in sorted(entries):
        m = _TEMP.fullmatch(entry)
        if not m or m["name"] != name:
            continue
        path = os.path.join(parent, entry)
        if m["kind"] == "old" and not os.path.lexists(target):
            os.rename(path, target)
        else:
            shutil.rmtree(path, ignore_errors=True)


@contextlib.contextmanager
def _locked(parent: str, name: str, out_dir: str, timeout: float) -> Iterator[None]:
    """Hold the lock file ``parent/.name.lock`` (``flock``), waiting up to ``timeout`` s."""
    if fcntl is None:
        yield
        return
    path = os.path.join(parent, f".{name}.lock")
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise _bad(out_dir, f"another run has been writing into it for more "
                               f"than {timeout:g} s (lock file {path})") from None
                time.sleep(0.05)
        yield
    finally:
        os.close(fd)  # releases the lock


# ----------------------------------------------------------------------------- writing


def write_outputs(result: Any, out_dir: str, plots: bool = True,
                  lock_timeout: float = LOCK_TIMEOUT,
                  formats: Sequence[str] = ("csv",)) -> list[str]:
    """Write every output file of ``result`` into ``out_dir``, replacing the folder's
    previous set as a whole (see the module's description); returns the paths. The
    trajectory is written once per format in ``formats`` (``analysis.formats.FORMATS``:
    ``trajectory.csv``, ``.npz``, ``.mat``, ``.parquet``), every number exactly.

    Raises :class:`ConfigError` (naming ``out_dir`` and ``--out``) when the folder cannot be
    written, and when another run holds it for more than ``lock_timeout`` s."""
    formats = check_formats(formats)
    return write_folder(out_dir, lambda tmp: _write_files(result, tmp, plots, formats),
                        lock_timeout)


def write_folder(out_dir: str, fill: Callable[[str], list[str]],
                 lock_timeout: float = LOCK_TIMEOUT) -> list[str]:
    """Replace the output folder ``out_dir`` as a whole by what ``fill(folder)`` writes into
    a new temporary folder (it returns the paths it wrote): under the folder's lock, the new
    set takes the old one's place only once ``fill`` has returned, so an error in it (or a
    kill) leaves the previous set and no partial one. Returns the paths as ``out_dir/NAME``.

    Raises :class:`ConfigError` (naming ``out_dir`` and ``--out``) as
    :func:`write_outputs` does."""
    target = check_out_dir(out_dir)
    parent, name = os.path.split(target)
    try:
        os.makedirs(parent, exist_ok=True)
        with _locked(parent, name, out_dir, lock_timeout):
            _recover(parent, name)
            check_out_dir(out_dir)  # again: another run may have changed it meanwhile
            tmp = _unique(parent, name, "tmp")
            os.mkdir(tmp)
            try:
                written = fill(tmp)
                _swap_in(tmp, target)
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
    except OSError as e:  # a full disk, a folder removed under us, ...
        raise _bad(out_dir, f"cannot write the files: {e.strerror or e}") from None
    return [os.path.join(out_dir, os.path.basename(p)) for p in written]


def check_formats(formats: Sequence[str], source: str = "--formats") -> tuple[str, ...]:
    """``formats`` as a tuple of known table formats (``ConfigError`` otherwise; parquet
    needs pyarrow, checked here so that a run is not lost to it afterwards)."""
    if isinstance(formats, str):
        formats = tuple(f.strip() for f in formats.split(","))
    out = tuple(dict.fromkeys(formats))
    if not out:
        raise ConfigError(source, "formats", f"give at least one of {', '.join(FORMATS)}")
    for f in out:
        if f not in FORMATS:
            raise ConfigError(source, "formats", f"unknown format {f!r} (known: "
                              f"{', '.join(FORMATS)})")
    if "parquet" in out and importlib.util.find_spec("pyarrow") is None:
        raise ConfigError(source, "formats", "parquet needs pyarrow: pip install "
                          "'rotorlab[pandas]'")
    return out


def _write_files(result: Any, out_dir: str, plots: bool,
                 formats: Sequence[str] = ("csv",)) -> list[str]:
    """Write the files of ``result`` into the existing folder ``out_dir``."""
    names, table = result.columns()
    tables = [write_table(names, table, os.path.join(out_dir, "trajectory"), f)
              for f in formats]
    measured = result.measured_columns()
    if measured is not None:      # what the controller saw, beside the truth
        tables += [write_table(*measured, os.path.join(out_dir, "measured"), f)
                   for f in formats]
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
    paths = [*tables, metrics_path, toml_path]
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
