"""The project's one compiler setting, where the compiled kernels are kept, and the notice
that a run is about to compile them.

Every kernel is compiled by numba with an on-disk cache, so the compile cost (about a
minute) is paid once per machine and kernel source, not once per process.

The cache key
-------------
numba on its own invalidates a cached kernel only when the kernel's own file changes, not
when a function it calls from another file (inlined into it by LLVM) or a constant it reads
from another module does. So rotorlab keeps its kernels in a folder named after a key of
every source they can depend on, ``$XDG_CACHE_HOME/rotorlab/numba-<key>`` (default
``~/.cache``; ``$NUMBA_CACHE_DIR/rotorlab-<key>`` when ``NUMBA_CACHE_DIR`` is set): a
change to any of that code gives a fresh folder, and a stale kernel is never loaded.

What the key covers (``KERNEL_MODULES``): the *kernel modules*, every module of the package
that imports ``numba``, this module or one of its decorators (they define or generate
compiled code: the plant, the integrator, the closed loop, every controller, reference and
disturbance plug-in, ``sim.dispatch``, which generates the plug-in dispatch at compile
time, and this module), and, transitively, every package module that one of them imports
outside a function body. Those are imported before any kernel compiles and bind the
globals that kernels read as compile-time constants (``layout``'s offsets, ``group``'s
rows, the registries, the plug-ins' configs). Importing a submodule also runs its parent
packages' ``__init__``, so those are in too, except the package's top-level
``__init__``, which only gathers the public names. A module enters the key as its syntax
tree without its bare string statements (docstrings), dumped without positions
(``ast.parse``, ``ast.dump``): comments, docstrings, blank lines and formatting do not
change the key; any other edit does, even one that could not change a kernel.

What it leaves out: the modules that no kernel module imports (``cli``, ``analysis``,
``bench``, ``sim.simulate``, ``sim.batch``, ``sim.external``, the scenario reader, ...) and
imports inside function bodies. They cannot change compiled code: a kernel reads its
arguments and the globals of its module, which the kernel modules' own import binds; the
code left out hands kernels data at run time, as arguments. This rests on two rules the
package keeps: no module rebinds another module's globals, and no kernel module calls,
while it is being imported, a function that imports a module outside the key. Plug-ins
registered from outside the package are in the kernel key string instead (``sim.dispatch``:
their names and a hash of their file), which is part of every main kernel's signature.

Computing the key reads and hashes every source file (2 to 7 ms here); parsing them all
takes 0.3 to 0.6 s, so what the key needs of each file is remembered by the hash of its
bytes (and of this file) in ``source-digests.json`` beside the cache folders, and only an
edited file is parsed again. Old versions' folders are never deleted.

numba's own check of each file
------------------------------
numba also stamps each kernel's cache index with its source file (numba 0.68: a hash of
the file's bytes; older versions: its modification time and size) and names the index file
after the kernel's first line number. Left alone, that undoes the point for the files whose
kernels Python calls: measured with the key above and numba's own locator, a docstring
edit in ``sim/closed_loop.py`` cost a 20 s run (13 s CPU) that recompiled the closed loop
(its callees' caches still loaded), and so did undoing the edit; one in
``models/dynamics.py`` cost nothing (a 2.0 s run: no kernel of that file is called from
Python in a run, and the closed loop's cached code already contains them). So for the
kernel modules rotorlab gives numba its own cache locator (``_KernelLocator``): the stamp is
the key itself (the check the folder name makes, which also keeps a ``NUMBA_CACHE_DIR``
shared between versions safe), and the files are named after the function and a
fingerprint of its bytecode, constants and names (``code_fingerprint``: no line numbers, no
docstring); numba's index still keys each entry by signature, CPU and the function's
bytecode. With it both edits above leave a run warm (1.9 s). Neither the folder nor the file
names depend on where the sources live, so two checkouts with the same kernel sources share
their compiled kernels. Tracebacks from compiled code keep the line numbers the kernel was
compiled with. Should numba's internals not be what the locator expects, numba's own
locator stays (per-file stamps: still never stale).

The compile notice
------------------
``compile_notice(kernel, key)`` is called by ``sim.dispatch.call_keyed``, through which
Python calls every main kernel, on its first call of a kernel and key: when that call
has to compile (no code compiled for this kernel key in the process, nor in the disk cache
for this CPU), it prints one line to stderr, once per process, with how long the last
compile of that kernel took on this machine, and records how long this one takes
(``compile-seconds.json``). Otherwise, and for a run that fails its checks before its
kernel is called, it prints nothing. ``ROTORLAB_QUIET=1`` silences it.
"""

from __future__ import annotations

import ast
import contextlib
import fcntl
import hashlib
import itertools
import json
import os
import secrets
import sys
import tempfile
import time
import types as pytypes
import warnings
from pathlib import Path
from typing import Any, Callable, Iterator

import llvmlite.binding

# Intel's SVML would give the lanes of a vectorised loop different sines than the scalar
# remainder lanes (glibc), and so a vehicle in a batch other results than alone; numba uses
# it only where it is installed (conda's icc_rt), and reads this switch at import
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

import numba  # noqa: E402
import numba.core.bytecode  # noqa: E402
import numba.core.caching  # noqa: E402

if numba.config.USING_SVML:         # numba was imported before rotorlab: switch SVML off
    numba.config.USING_SVML = False
    llvmlite.binding.set_option("rotorlab", "-vector-library=none")
# numba re-reads its settings from the environment at a compile when a NUMBA_ variable has
# changed since it last read them, as the switch above has if numba was imported first: read
# them now, so that it does not later drop the CACHE_DIR set below
numba.core.config.reload_config()

PACKAGE = Path(__file__).resolve().parent
"""The package folder whose sources key the cache."""

KEY_VERSION = 1
"""Bumped when what the key covers or how it is computed changes."""

_SELF = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:16]

# --- the key -----------------------------------------------------------------------------


def _is_doc(stmt: ast.stmt) -> bool:
    return (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)
            and isinstance(stmt.value.value, str))


def _normalise(tree: ast.Module) -> str:
    # drops every bare string statement (docstrings) from ``tree``, in place
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            stmts = getattr(node, field, None)
            if isinstance(stmts, list) and any(isinstance(s, ast.stmt) and _is_doc(s)
                                               for s in stmts):
                setattr(node, field, [s for s in stmts if not _is_doc(s)])
    return ast.dump(tree)


def normalised_source(source: str | bytes) -> str:
    """``source`` as the key sees it: its syntax tree without docstrings (every bare string
    statement), dumped without positions, so blind to comments and formatting."""
    return _normalise(ast.parse(source))


def _module_level(node: ast.AST) -> list[ast.AST]:
    # the import statements that run when the module is imported: everywhere but inside
    # function bodies (class bodies, if/try/with blocks run)
    found: list[ast.AST] = []
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            found.append(child)
        else:
            found.extend(_module_level(child))
    return found


def _absolute(module: str | None, level: int, name: str, is_package: bool) -> str:
    # the absolute name of "from <level dots><module> import ..." in module ``name``
    if level == 0:
        return module or ""
    parts = name.split(".") if is_package else name.split(".")[:-1]
    if level > 1:
        parts = parts[:len(parts) - (level - 1)]
    return ".".join(parts + ([module] if module else []))


_NOT_COMPILING = {"compile_notice", "cache_dir", "cache_root", "KEY", "KERNEL_MODULES"}
"""Names of this module that compile nothing: importing only these does not make a module a
kernel module."""


def module_facts(source: bytes, name: str, is_package: bool) -> dict[str, Any]:
    """What the key needs of module ``name``: ``digest`` (of its normalised source),
    ``imports`` (``[module, [names]]`` of each import outside function bodies; no names for
    ``import module``) and ``kernel`` (whether it imports, anywhere, ``numba``, ``_jit`` or
    one of its decorators). A file that does not parse counts as a kernel module, by the
    hash of its bytes."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return {"digest": "bytes:" + hashlib.sha256(source).hexdigest(), "imports": [],
                "kernel": True}
    jit = name.split(".")[0] + "._jit"
    kernel = False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node.module, node.level, name, is_package)
            mods = [f"{base}.{a.name}" for a in node.names]
            if base == jit and not {a.name for a in node.names} <= _NOT_COMPILING:
                mods.append(jit)
            elif base != jit:
                mods.append(base)
        else:
            continue
        kernel = kernel or any(m == "numba" or m.startswith("numba.") or m == jit
                               for m in mods)
    imports: list[list[Any]] = []
    for node in _module_level(tree):
        if isinstance(node, ast.Import):
            imports.extend([a.name, []] for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            imports.append([_absolute(node.module, node.level, name, is_package),
                            [a.name for a in node.names]])
    digest = hashlib.sha256(_normalise(tree).encode()).hexdigest()
    return {"digest": digest, "imports": imports, "kernel": kernel}


def _modules(root: Path) -> dict[str, Path]:
    # module name -> file, for every .py file of the package at ``root``
    out = {}
    for p in sorted(root.rglob("*.py")):
        if p.name.startswith(".") or not p.is_file():
            continue            # editors' lock files and the like
        parts = p.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join((root.name,) + parts)] = p
    return out


def _memo_path() -> Path:
    return cache_root() / "source-digests.json"


def _load_memo(path: Path | None) -> dict[str, Any]:
    if path is None:
        return {}
    try:
        data = json.loads(path.read_text())
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def _write_json(path: Path, data: Any) -> None:
    # atomically (other processes may read or write it at the same time); best effort
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(data, f)
        os.replace(tmp, path)
    except OSError:
        pass


def _all_facts(root: Path, memo_path: Path | None) -> tuple[dict[str, Path],
                                                            dict[str, dict[str, Any]]]:
    files = _modules(root)
    memo = _load_memo(memo_path)
    facts, fresh = {}, {}
    # facts depend on the bytes, the module's name, and the code that extracts them
    tag = f"{_SELF}|{sys.version_info[0]}.{sys.version_info[1]}|"
    for name, path in files.items():
        source = path.read_bytes()
        h = hashlib.sha256(tag.encode() + name.encode() + b"|" + source).hexdigest()[:32]
        f = memo.get(h)
        if not (isinstance(f, dict) and {"digest", "imports", "kernel"} <= f.keys()):
            f = module_facts(source, name, path.name == "__init__.py")
            fresh[h] = f
        facts[name] = f
        memo.pop(h, None)
        memo[h] = f              # most recently used last
    if fresh and memo_path is not None:
        _write_json(memo_path, dict(list(memo.items())[-1000:]))
    return files, facts


def _closure(top: str, files: dict[str, Path], facts: dict[str, dict[str, Any]]) -> list[str]:
    def with_parents(m: str) -> list[str]:
        # m and the parent packages whose __init__ importing m runs (not the top one)
        parts = m.split(".")
        return [".".join(parts[:i]) for i in range(2, len(parts) + 1)] or [m]

    todo = [p for m, f in facts.items() if f["kernel"] for p in with_parents(m)]
    seen: set[str] = set()
    while todo:
        m = todo.pop()
        if m in seen or m not in files:
            continue
        seen.add(m)
        for base, names in facts[m]["imports"]:
            if base != top and not base.startswith(top + "."):
                continue
            deps = [f"{base}.{n}" for n in names if f"{base}.{n}" in files]
            if len(deps) < len(names) or not names:
                deps.append(base)          # a name bound in ``base`` itself
            todo.extend(p for d in deps for p in with_parents(d))
    return sorted(seen)


def kernel_sources(root: Path = PACKAGE,
                   memo_path: Path | None = None) -> tuple[str, dict[str, Path]]:
    """``(key, modules)`` of the package at ``root``: the cache key, a hash of the
    normalised sources of its kernel modules, and those modules' files by module name (see
    the module's docstring). ``memo_path``: where parsed facts are remembered (``None``:
    parse every file)."""
    files, facts = _all_facts(root, memo_path)
    modules = _closure(root.name, files, facts)
    h = hashlib.sha256(f"rotorlab-kernels-{KEY_VERSION}\n".encode())
    for m in modules:
        h.update(f"{m} {facts[m]['digest']}\n".encode())
    return h.hexdigest()[:16], {m: files[m] for m in modules}


# --- where the kernels are cached --------------------------------------------------------


def cache_root() -> Path:
    """The folder that holds every version's kernel folder: ``$NUMBA_CACHE_DIR`` if set,
    else ``$XDG_CACHE_HOME/rotorlab`` (default ``~/.cache/rotorlab``)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rotorlab"


KEY, KERNEL_MODULES = kernel_sources(memo_path=_memo_path())
"""The cache key of this version's kernel sources, and the files it covers by module name
(``kernel_sources``)."""


def cache_dir() -> str:
    """Where this version's compiled kernels are cached."""
    prefix = "rotorlab-" if os.environ.get("NUMBA_CACHE_DIR") else "numba-"
    return str(cache_root() / f"{prefix}{KEY}")


def code_fingerprint(func: pytypes.FunctionType) -> str:
    """A hash of ``func``'s compiled code without line numbers or docstring: its bytecode,
    constants (nested code objects by their own fingerprint), names and argument counts."""
    h = hashlib.sha256()

    def feed(co: pytypes.CodeType, doc: object) -> None:
        h.update(co.co_code)
        h.update(repr((co.co_argcount, co.co_posonlyargcount, co.co_kwonlyargcount,
                       co.co_flags, co.co_names, co.co_varnames, co.co_freevars,
                       co.co_cellvars)).encode())
        for i, c in enumerate(co.co_consts):
            if i == 0 and c is doc:
                continue        # the docstring's slot (None: no docstring)
            if isinstance(c, pytypes.CodeType):
                h.update(b"<code>")
                feed(c, None)
            else:
                h.update(_const_repr(c).encode())
    feed(func.__code__, func.__doc__)
    return h.hexdigest()[:12]


def _const_repr(c: object) -> str:
    # a constant's repr, the same in every process (a frozenset's order is not)
    if isinstance(c, (tuple, frozenset)):
        items = [_const_repr(x) for x in c]
        if isinstance(c, frozenset):
            items.sort()
        return f"{type(c).__name__}({', '.join(items)})"
    return f"{type(c).__name__}:{c!r}"


_kernel_files: set[Path] = set()


class _KernelLocator(numba.core.caching._CacheLocator):
    """numba's cache locator for the kernel modules: in ``cache_dir()``, stamped with the
    key, named without line numbers (see the module's docstring)."""

    def __init__(self, py_func: Any, py_file: str) -> None:
        self._py_file = py_file
        rel = Path(py_file).resolve().relative_to(PACKAGE)
        self._cache_path = os.path.join(cache_dir(), *rel.parent.parts)
        self._fingerprint = code_fingerprint(py_func)

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        return KEY

    def get_disambiguator(self) -> str:
        return self._fingerprint

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> _KernelLocator | None:
        try:
            if Path(py_file).resolve() not in _kernel_files:
                return None
            self = cls(py_func, py_file)
            self.ensure_cache_path()
        except (OSError, ValueError, AttributeError):
            return None      # numba's own locators take over
        return self


def _install_locator() -> bool:
    impl = getattr(numba.core.caching, "CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):
        return False
    _kernel_files.update(p.resolve() for p in KERNEL_MODULES.values())
    if _KernelLocator not in classes:
        classes.insert(0, _KernelLocator)
    return True


@contextlib.contextmanager
def _index_lock(index_path: str) -> Iterator[None]:
    # an exclusive lock on a file beside a cache index, held while one process reads or
    # writes the index and its data file (a cache folder without its directory yet: none)
    try:
        f = open(index_path + ".lock", "a")
    except OSError:
        yield
        return
    with f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _install_index_lock() -> None:
    """numba's cache saves an overload in three steps (read the index, pick a free data file
    name, write the index, then the data) with no lock, so two processes compiling two
    overloads of one kernel at once (the test suite's two workers, a run beside them) can
    leave the index naming one overload and its data file holding the other's machine
    code, which a later process then loads and runs. Each save and load takes the index's
    lock, so they happen one at a time."""
    cls = getattr(numba.core.caching, "IndexDataCacheFile", None)
    if cls is None or getattr(cls, "_rotorlab_locked", False):
        return
    save, load = cls.save, cls.load

    def locked_save(self: Any, key: Any, data: Any) -> None:
        with _index_lock(self._index_path):
            save(self, key, data)

    def locked_load(self: Any, key: Any) -> Any:
        with _index_lock(self._index_path):
            return load(self, key)

    cls.save, cls.load, cls._rotorlab_locked = locked_save, locked_load, True


_install_index_lock()


def _install_process_uids() -> None:
    """numba names each compiled function's machine code after its qualified name, its
    argument types and a number from a counter that starts at 1 in every process
    (``FunctionIdentity._unique_ids``). Two processes that compile in different orders give
    one name to two different functions: the closures ``sim.dispatch`` generates share a
    qualified name and argument types, and differ only by what they call. A process that
    has compiled one of them and then loads a cached kernel that holds the other calls the
    body it already has, and the kernel computes something else. A cold test run showed
    it: 15 batch-against-single tests failed in one worker, each batch vehicle flown by
    another controller's law. Counting from a random 64-bit start per process makes the
    names of two processes differ (numba issue 10486); within one process they stay
    distinct as before, and a process forked from one draws a start of its own. Only the
    names change: the cache's index keys do not contain them."""
    ident = getattr(numba.core.bytecode, "FunctionIdentity", None)
    if ident is None or getattr(ident, "_rotorlab_uids", False):
        return
    if not isinstance(getattr(ident, "_unique_ids", None), itertools.count):
        warnings.warn("rotorlab: numba no longer numbers its functions as this version "
                      "expects (FunctionIdentity._unique_ids); two processes sharing the "
                      "compile cache may then run each other's code", RuntimeWarning,
                      stacklevel=2)
        return

    def fresh() -> None:
        ident._unique_ids = itertools.count(secrets.randbits(64) << 20)
    fresh()
    os.register_at_fork(after_in_child=fresh)   # a forked child draws its own start
    ident._rotorlab_uids = True


_install_process_uids()

if not _install_locator() or not os.environ.get("NUMBA_CACHE_DIR"):
    # other numba code (plug-ins outside the package) caches beside rotorlab's kernels, as
    # before; without the locator this is what keeps rotorlab's kernels apart per key
    numba.config.CACHE_DIR = cache_dir()

# --- the compile notice ------------------------------------------------------------------

_announced = False


def _compile_times_path() -> Path:
    return cache_root() / "compile-seconds.json"


def _has_compiled(kernel: Any, key: str) -> bool | None:
    # True: calling ``kernel`` with kernel key ``key`` reuses compiled code (this process's
    # or the disk cache's); False: it compiles; None: cannot tell
    try:
        lit = numba.types.literal(key)
        if any(lit in sig for sig in kernel.overloads):
            return True
        index = kernel._cache._cache_file._load_index()   # {} unless fresh (same stamp)
        magic = kernel.targetctx.codegen().magic_tuple()
        return any(lit in k[0] and k[1] == magic for k in index)
    except Exception:  # noqa: BLE001  (numba internals moved: stay quiet)
        return None


def _about(seconds: float | None) -> str:
    if seconds is None:
        return "typically 1 to 2 minutes"
    if seconds < 90:
        return f"about {max(5, 5 * round(seconds / 5)):.0f} s on this machine"
    return f"about {round(seconds / 60):.0f} minutes on this machine"


def compile_notice(kernel: Any, key: str, *also: Any) -> Callable[..., Any]:
    """``kernel`` itself, unless calling it (or a kernel in ``also``, called next to it)
    with kernel key ``key`` has to compile first: then a line saying so goes to stderr now
    (once per process; ``ROTORLAB_QUIET=1``: never) and the returned wrapper of ``kernel``
    records how long the compile took, for the next notice. Call it right before the
    kernel, after every check of the input."""
    global _announced
    if _announced or os.environ.get("ROTORLAB_QUIET", "") not in ("", "0"):
        return kernel
    if all(_has_compiled(k, key) is not False for k in (kernel, *also)):
        return kernel
    _announced = True
    name = kernel.py_func.__qualname__
    last = _load_memo(_compile_times_path()).get(name)
    last = float(last) if isinstance(last, (int, float)) else None
    sys.stderr.write(f"rotorlab: compiling the simulation kernels for this version "
                     f"(once; {_about(last)}) ...\n")
    sys.stderr.flush()
    t0 = time.perf_counter()
    pending = True

    def first_call(*args: Any) -> Any:
        nonlocal pending
        out = kernel(*args)
        if pending:
            pending = False
            t = _load_memo(_compile_times_path())
            t[name] = round(time.perf_counter() - t0, 1)
            _write_json(_compile_times_path(), t)
        return out
    return first_call


# --- the decorators ----------------------------------------------------------------------

jit = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
"""Decorator for scalar kernels: no parallelism, no fast-math (results are bit-for-bit the
same whether a vehicle runs alone or in a batch), and no numba runtime (NRT). Without the
runtime a kernel cannot allocate arrays, and it does no reference counting of the arrays it
handles: with the runtime, the atomic increments and decrements of array reference counts
took a third of the closed loop's time (perf, one thread) and contended between threads.
Callers allocate (``jit_alloc``) and pass arrays in."""

INLINE_THRESHOLD = 20_000
"""LLVM's inline threshold while rotorlab compiles (its default, 225, is far too small for a
control law or the plant's derivative). The per-step kernels are written as one function
per vehicle and lane (``layout.LANES``) called inside loops over the lanes; only when LLVM
inlines the whole callee into the loop can it vectorise the loop (several vehicles per SIMD
instruction) and fold the row offsets, which are compile-time constants at the call site.
numba's own inlining (``inline="always"``, at its IR level) does the same but did not
finish on the closed loop (more than 12 CPU minutes and 9.9 GB before it was stopped), so
rotorlab leaves inlining to LLVM. 20,000 inlines every control law into its lane loop; with
100,000 LLVM also inlined the whole closed loop into each batch driver: the first batch
compiled in 177 s instead of 116 s and ran no faster. The setting is process-wide: other
numba code compiled in the same process is inlined more eagerly too (faster or larger,
never different results)."""
llvmlite.binding.set_option("rotorlab", f"-inline-threshold={INLINE_THRESHOLD}")

jit_inline = jit
"""``jit`` for a function meant to be inlined into its callers by LLVM (see
``INLINE_THRESHOLD``): the per-lane kernels and the scalar helpers they call."""

jit_alloc = numba.njit(cache=True, nogil=True, error_model="numpy")
"""``jit`` with the numba runtime, for kernels that allocate arrays; keep them out of the
per-step path."""
