"""The compile cache's key, numba's cache locator for the kernel modules, and the notice
that a run compiles: none of these tests compiles rotorlab's kernels (a minute); the ones
that need numba compile a two-line function."""

from __future__ import annotations

import os
import shutil
import textwrap
from pathlib import Path
from typing import Any, Callable

import numba
import pytest

from rotorlab import _jit

SRC = Path(_jit.__file__).resolve().parent


# --- the key -----------------------------------------------------------------------------

def test_normalised_source_ignores_docstrings_comments_and_layout() -> None:
    a = '''
"""Module doc."""
X = 1  # a comment

def f(x):
    """Doc."""
    return x + X
'''
    b = '''
"""Another module doc,
on two lines."""


X = 1

def f(x):   # another comment
    """Other doc."""
    "a bare string statement is a no-op too"
    return (x
            + X)
'''
    assert _jit.normalised_source(a) == _jit.normalised_source(b)
    assert _jit.normalised_source(a) != _jit.normalised_source(a.replace("X = 1", "X = 2"))
    assert (_jit.normalised_source(a)
            != _jit.normalised_source(a.replace("x + X", "X + x")))


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "pkg"
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text))
    return root


SYNTHETIC = {
    "__init__.py": "from . import cli, kernels\n",
    "_jit.py": "import numba\n",
    "kernels.py": """
        from ._jit import numba
        from . import consts as C
        from .sub.mod import helper
        from .plugin import *

        def later():
            from . import lazy
        """,
    "consts.py": "from .deep import N\nM = N + 1\n",
    "deep.py": "N = 3\n",
    "sub/__init__.py": "from . import other\n",
    "sub/mod.py": "def helper(): pass\n",
    "sub/other.py": "Y = 2\n",
    "plugin.py": "class Config:\n    import json\n",
    "lazy.py": "Z = 1\n",
    "cli.py": "from .kernels import later\n",
    "unused.py": "W = 0\n",
}


def test_kernel_modules_follow_module_level_imports(tmp_path: Path) -> None:
    root = _package(tmp_path, SYNTHETIC)
    _, modules = _jit.kernel_sources(root)
    # the kernel modules, what they import outside functions, and the parent package
    # __init__ that importing sub.mod runs (and what it imports); not the top __init__,
    # not lazy imports, not the modules that only use the kernels
    assert sorted(modules) == ["pkg._jit", "pkg.consts", "pkg.deep", "pkg.kernels",
                               "pkg.plugin", "pkg.sub", "pkg.sub.mod", "pkg.sub.other"]


def test_key_of_a_synthetic_package(tmp_path: Path) -> None:
    root = _package(tmp_path, SYNTHETIC)
    key, _ = _jit.kernel_sources(root)

    def key_after(name: str, text: str) -> str:
        old = (root / name).read_text()
        (root / name).write_text(textwrap.dedent(text))
        try:
            return _jit.kernel_sources(root)[0]
        finally:
            (root / name).write_text(old)

    assert key_after("deep.py", "N = 3  # the same\n") == key
    assert key_after("deep.py", "N = 4\n") != key                  # a constant's source
    assert key_after("cli.py", "X = 1\n") == key                   # no kernel reads it
    assert key_after("lazy.py", "Z = 2\n") == key                  # imported in a function
    assert key_after("unused.py", "import numba\n") != key         # now a kernel module
    assert key_after("kernels.py", SYNTHETIC["kernels.py"] + "\nimport pkg.unused\n") != key


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "rotorlab"
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, (path, old)
    path.write_text(text.replace(old, new, 1))


def test_key_of_the_package(tmp_path: Path) -> None:
    # on a copy of rotorlab's own sources: the key follows the kernels' code only
    root = _copy(tmp_path)
    memo = tmp_path / "memo.json"
    key, modules = _jit.kernel_sources(root, memo)
    assert key == _jit.KEY and sorted(modules) == sorted(_jit.KERNEL_MODULES)
    for needed in ("_jit", "layout", "group", "sim.closed_loop", "sim.dispatch",
                   "sim.integrate", "models.dynamics", "control.lqr", "control.smc",
                   "references.circle", "disturbances.wrench", "registry"):
        assert f"rotorlab.{needed}" in modules
    for left_out in ("cli", "bench", "analysis.output", "analysis.plots", "sim.simulate",
                     "sim.batch", "envs", "envs.core", "envs.env", "rotations"):
        assert f"rotorlab.{left_out}" not in modules

    def key_now() -> str:
        return _jit.kernel_sources(root, memo)[0]

    cl = root / "sim" / "closed_loop.py"
    _edit(cl, '"""The compiled closed loop:', '"""The compiled closed loop\n(reworded):')
    _edit(cl, "    numba.literally(key)\n", "    numba.literally(key)  # a comment\n\n")
    _edit(root / "cli.py", "EXIT_OK, EXIT_INTERNAL", "_X = 1\nEXIT_OK, EXIT_INTERNAL")
    _edit(root / "analysis" / "output.py", "\n\n", "\n\n_Y = 2\n\n")
    assert key_now() == key
    for path, old, new in (
            (root / "layout.py", "LANES = 64", "LANES = 32"),
            (root / "group.py", 'GROUP.add("live",', 'GROUP.add("alive",'),
            (root / "models" / "dynamics.py", "import numpy as np",
             "import numpy as np\n_Z = 0"),
            (root / "sim" / "dispatch.py", "        seq(t, G, nl)",
             "        seq(t, G, nl)\n        pass"),
            (cl, "STATUS_OK, STATUS_NONFINITE, STATUS_OVERSPEED, STATUS_FLIP = 0, 1, 2, 3",
             "STATUS_OK, STATUS_NONFINITE, STATUS_OVERSPEED, STATUS_FLIP = 0, 1, 3, 2")):
        old_text = path.read_text()
        _edit(path, old, new)
        assert key_now() != key, path
        path.write_text(old_text)
    assert key_now() == key
    # the memo gives what parsing everything again gives
    assert _jit.kernel_sources(root)[0] == key


def test_the_memo_is_used_and_survives_garbage(tmp_path: Path) -> None:
    root = _package(tmp_path, SYNTHETIC)
    memo = tmp_path / "memo.json"
    key, _ = _jit.kernel_sources(root, memo)
    assert memo.is_file()
    assert _jit.kernel_sources(root, memo)[0] == key
    memo.write_text("not json")
    assert _jit.kernel_sources(root, memo)[0] == key


def test_code_fingerprint_ignores_lines_and_docstring() -> None:
    ns: dict[str, object] = {}
    exec(compile("def f(x):\n    return x + 1.5\n", "a.py", "exec"), ns)
    f1 = ns["f"]
    exec(compile('\n\n\ndef f(x):\n    """doc"""\n    return (x +\n 1.5)\n', "a.py",
                 "exec"), ns)
    f2 = ns["f"]
    exec(compile("def f(x):\n    return x + 2.5\n", "a.py", "exec"), ns)
    f3 = ns["f"]
    exec(compile("def f(y):\n    return y + 1.5\n", "a.py", "exec"), ns)
    f4 = ns["f"]
    fp = _jit.code_fingerprint
    assert fp(f1) == fp(f2)  # type: ignore[arg-type]
    assert len({fp(f1), fp(f3), fp(f4)}) == 3  # type: ignore[arg-type]


# --- numba's cache locator for the kernel modules ----------------------------------------

def test_kernels_use_the_key_locator() -> None:
    from rotorlab.group import at
    from rotorlab.sim.closed_loop import run_group

    for kernel in (at, run_group):
        locator = kernel._cache._impl.locator
        assert isinstance(locator, _jit._KernelLocator)
        assert locator.get_source_stamp() == _jit.KEY
        assert Path(locator.get_cache_path()).is_relative_to(_jit.cache_dir())
        # named without its line number: a docstring edit above it does not rename it
        assert locator.get_disambiguator() == _jit.code_fingerprint(kernel.py_func)


def _outside(py_func):  # type: ignore[no-untyped-def]
    return py_func


def test_locator_leaves_other_code_alone() -> None:
    assert _jit._KernelLocator.from_function(_outside, __file__) is None


# --- the compile notice ------------------------------------------------------------------

def _keyed(key, x):  # type: ignore[no-untyped-def]
    numba.literally(key)
    return x + 1


Factory = Callable[[], Any]


@pytest.fixture
def fresh_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Factory:
    """A dispatcher factory caching into an empty folder; the notice not yet shown; the
    compile times kept in ``tmp_path``."""
    # (not through NUMBA_CACHE_DIR: numba re-reads its settings when a NUMBA_ variable
    # changes, and would drop rotorlab's for the rest of the session)
    monkeypatch.delenv("ROTORLAB_QUIET", raising=False)
    monkeypatch.setattr(_jit, "cache_root", lambda: tmp_path)
    monkeypatch.setattr(_jit, "_announced", False)
    numba.core.config.reload_config()
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "numba"))

    def make() -> Any:
        return numba.njit(cache=True)(_keyed)
    return make


def test_has_compiled_reads_the_process_and_the_disk_cache(fresh_cache: Factory) -> None:
    f = fresh_cache()
    assert _jit._has_compiled(f, "k1") is False
    assert f("k1", 1) == 2
    assert _jit._has_compiled(f, "k1") is True          # compiled in this process
    g = fresh_cache()                                   # a new process, as it were
    assert not g.overloads
    assert _jit._has_compiled(g, "k1") is True          # in the disk cache
    assert _jit._has_compiled(g, "k2") is False         # another kernel key


def test_notice_once_and_only_when_cold(fresh_cache: Factory,
                                        capsys: pytest.CaptureFixture[str],
                                        tmp_path: Path) -> None:
    f = fresh_cache()
    run = _jit.compile_notice(f, "cold")
    err = capsys.readouterr().err
    assert err.startswith("rotorlab: compiling the simulation kernels")
    assert err.count("\n") == 1
    assert "typically" in err                           # nothing measured yet
    assert run("cold", 1) == 2 and run("cold", 2) == 3
    assert "_keyed" in _jit._load_memo(tmp_path / "compile-seconds.json")
    # once per process, whatever compiles next
    assert _jit.compile_notice(f, "also-cold") is f
    assert capsys.readouterr().err == ""
    # warm: nothing, and the kernel itself
    _jit._announced = False
    assert _jit.compile_notice(f, "cold") is f          # compiled in this process
    g = fresh_cache()
    assert _jit.compile_notice(g, "cold") is g          # in the disk cache
    assert capsys.readouterr().err == ""
    # the next cold compile says how long the last one took
    _jit.compile_notice(fresh_cache(), "new-key")
    assert "on this machine" in capsys.readouterr().err


def test_notice_can_be_silenced(fresh_cache: Factory, capsys: pytest.CaptureFixture[str],
                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROTORLAB_QUIET", "1")
    f = fresh_cache()
    assert _jit.compile_notice(f, "cold") is f
    assert capsys.readouterr().err == ""


def test_no_notice_for_a_run_that_fails_its_checks(monkeypatch: pytest.MonkeyPatch) -> None:
    import rotorlab.sim.dispatch as D
    import rotorlab.sim.simulate as S
    from rotorlab.errors import ConfigError
    from rotorlab.scenarios.scenario import load_scenario

    calls: list[tuple[Any, ...]] = []
    monkeypatch.setattr(D, "compile_notice", lambda *a: calls.append(a))
    with pytest.raises((ConfigError, ValueError)):
        S.simulate(load_scenario("tilt-stabilize"), duration=-1.0)
    assert calls == []


_TWO_CLOSURES = '''
import numba

def make(c):
    @numba.njit
    def helper(x):
        s = 0.0
        for i in range(int(x)):
{body}
        return s
    return helper

h1 = make(1.0)
h2 = make(2.0)

@numba.njit(cache=True)
def f(x):
    return h1(x) + h1(x + 1.0) + h1(x + 2.0)
'''

_LATER_PROCESS = '''
import sys
if sys.argv[2] == "rotorlab":
    import rotorlab  # noqa: F401
import numba
import twoclosures as m
for i in range(int(sys.argv[1])):    # compile this many functions first
    exec(f"@numba.njit\\ndef d{i}(x): return x\\nd{i}(1.0)")
m.h2(10.0)                          # compiled here: one of the two closures
v = m.f(10.0)                       # loaded from the first process's cache
print(sum(m.f.stats.cache_hits.values()), repr(v))
'''


def test_a_cached_kernel_calls_its_own_callees_beside_a_fresh_twin(tmp_path: Path) -> None:
    # numba numbers every compiled function from 1 in each process and names its machine
    # code by qualified name, argument types and that number: two closures of one factory
    # can get one name in two processes. A process that compiled one of them and then
    # loads a cached caller of the other ran the body it had (numba issue 10486); rotorlab
    # numbers from a random start per process (``_jit._install_process_uids``)
    import subprocess
    import sys

    body = "\n".join(f"            s = s * 1.0000001 + ((i * {k}) % 13) * c - s * 1e-12"
                     for k in range(1, 30))        # too large for LLVM to inline
    (tmp_path / "twoclosures.py").write_text(_TWO_CLOSURES.format(body=body))
    (tmp_path / "later.py").write_text(_LATER_PROCESS)
    path = os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")]))
    env = {**os.environ, "PYTHONPATH": path, "NUMBA_CACHE_DIR": str(tmp_path / "c")}

    def run(*args: str) -> tuple[int, float]:
        out = subprocess.run([sys.executable, *args], cwd=tmp_path, env=env, text=True,
                             capture_output=True, check=True).stdout
        hits, value = out.strip().splitlines()[-1].split()
        return int(hits), float(value)

    # the first process: plain numba, h1 and f compiled, f cached
    _, want = run("-c", "import twoclosures as m; print(0, repr(m.f(10.0)))")
    # with numba's own numbering, compiling n functions first puts h2 on h1's number for
    # some small n (1 with numba 0.68); if numba ever numbers functions apart by itself,
    # this fails and _install_process_uids may go
    for n in range(3):
        hits, plain = run("later.py", str(n), "numba")
        assert hits >= 1                                 # f came from the cache
        if plain != want:
            break
    assert plain != want, "numba's numbering no longer collides"
    # the same process with rotorlab imported runs f's own callee
    hits, fixed = run("later.py", str(n), "rotorlab")
    assert hits >= 1 and fixed == want
