"""The documentation is the repository's own.

README.md and every docs/*.md point at nothing outside the repository (no ``shared/``, no
absolute or home paths, no URLs), every relative link and every path they give in backticks
exists in the repository, every ``rotorlab.<module>.<name>`` they cite exists, and every test
they name exists. docs/errata.md gives a test for each erratum and names every test of
tests/test_errata.py.

Each check is a function from a page's text to a list of problems, so that the last test
can show on made-up pages that each check does fail.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [ROOT / "README.md"] + DOCS
ERRATA = ROOT / "docs" / "errata.md"
ERRATA_TESTS = ROOT / "tests" / "test_errata.py"

_PAGE_IDS = [str(p.relative_to(ROOT)) for p in PAGES]


def _generated_pages() -> dict[str, str]:
    """The pages the site generates (docs/_hooks/generated_pages.py): name -> markdown."""
    spec = importlib.util.spec_from_file_location(
        "generated_pages", ROOT / "docs" / "_hooks" / "generated_pages.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.pages()


GENERATED = _generated_pages()

# --------------------------------------------------------------------------- reading pages


def strip_fences(text: str) -> str:
    """The text outside fenced code blocks (their lines replaced by empty ones)."""
    out, fenced = [], False
    for line in text.split("\n"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            out.append("")
        else:
            out.append("" if fenced else line)
    return "\n".join(out)


def code_spans(text: str) -> list[str]:
    """Inline code spans outside fenced blocks, whitespace (line breaks) collapsed."""
    parts = strip_fences(text).split("`")
    return [" ".join(p.split()) for p in parts[1::2]]


def heading_anchors(text: str) -> set[str]:
    """GitHub's anchors of a page's headings (lower case, punctuation dropped, spaces to
    hyphens, a repeated heading numbered)."""
    seen: dict[str, int] = {}
    anchors = set()
    for line in strip_fences(text).split("\n"):
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        anchors.add(slug if n == 0 else f"{slug}-{n}")
    return anchors


def names_of_tests(path: Path) -> set[str]:
    """Names of the test functions (module level and in classes) of a test file."""
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and \
                node.name.startswith("test_"):
            names.add(node.name)
    return names


def _inside_repo(p: Path) -> bool:
    try:
        p.resolve().relative_to(ROOT)
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------- checks

_OUTSIDE = [
    (re.compile(r"shared/"), "names shared/ (outside the repository)"),
    (re.compile(r"\b[a-zA-Z][a-zA-Z0-9+.-]*://"), "gives a URL"),
    (re.compile(r"(?:^|[\s`(\"'\[<=])/[A-Za-z]"), "gives an absolute path"),
    (re.compile(r"(?:^|[\s`(\"'\[<=])~/"), "gives a path in a home folder"),
    (re.compile(r"\b[A-Za-z]:\\"), "gives a Windows path"),
]


def outside_references(text: str) -> list[str]:
    """Anything in the whole page (fenced blocks included) that points outside the
    repository."""
    problems = []
    for n, line in enumerate(text.split("\n"), 1):
        for rx, what in _OUTSIDE:
            if rx.search(line):
                problems.append(f"line {n} {what}: {line.strip()}")
    return problems


_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]*)(?:\s+\"[^\"]*\")?\)")


def broken_links(text: str, page: Path) -> list[str]:
    """Relative markdown links ``[..](path#anchor)`` that do not lead to an existing file
    of the repository (or to an existing heading of it)."""
    problems = []
    for target in _LINK.findall(strip_fences(text)):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path) if path else page
        if re.match(r"[a-zA-Z][a-zA-Z0-9+.-]*:", target) or path.startswith(("/", "~")):
            problems.append(f"link {target!r} is not a relative path")
        elif not _inside_repo(dest):
            problems.append(f"link {target!r} leaves the repository")
        elif dest.parent == ROOT / "docs" and dest.name in GENERATED and not dest.exists():
            if anchor and anchor not in heading_anchors(GENERATED[dest.name]):
                problems.append(f"link {target!r}: no such heading in the generated "
                                f"{dest.name}")
        elif not dest.exists():
            problems.append(f"link {target!r}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in heading_anchors(
                dest.read_text()):
            problems.append(f"link {target!r}: no such heading in {path or page.name}")
    return problems


def _exists(base: Path, token: str) -> bool:
    if "*" in token:
        return any(base.glob(token.rstrip("/")))
    return (base / token).exists()


_EXTENSIONS = ("md", "py", "toml", "txt", "csv", "json", "png", "cfg", "ini", "yml",
               "yaml", "sh")
_PATHLIKE = re.compile(r"^[\w.*-]+(/[\w.*-]+)*/?$")


def missing_paths(text: str, page: Path) -> list[str]:
    """Paths in backticks (``dir/file.ext``, ``dir/``, ``tests/file.py::name``) that do not
    exist in the repository, relative to its root or to the page. Placeholders
    (``<file>``) are skipped."""
    problems = []
    for span in code_spans(text):
        token = span.split("::", 1)[0]
        if "<" in token or " " in token or "/" not in token:
            continue
        if token.startswith(("/", "~")) or ".." in token.split("/"):
            problems.append(f"`{span}` points outside the repository")
            continue
        last = token.rstrip("/").rsplit("/", 1)[-1]
        if not _PATHLIKE.match(token) or not (token.endswith("/") or (
                "." in last and last.rsplit(".", 1)[1] in _EXTENSIONS)):
            continue                            # a formula such as `dTheta/dt` or `rad/s`
        if not any(_exists(base, token) for base in (ROOT, page.parent)):
            problems.append(f"`{span}`: no such file or folder in the repository")
    return problems


def _rotorlab_top_names() -> set[str]:
    pkg = ROOT / "src" / "rotorlab"
    names = {p.stem for p in pkg.glob("*.py")}
    names |= {p.name for p in pkg.iterdir() if (p / "__init__.py").exists()}
    return names


_DOTTED = re.compile(r"^(?:rotorlab\.)?([A-Za-z_]\w*)((?:\.[A-Za-z_]\w*)+)$")


def resolve(dotted: str) -> bool:
    """Whether ``rotorlab.a.b.c`` (or ``a.b.c`` inside rotorlab) names a module or an
    attribute that exists."""
    parts = dotted.removeprefix("rotorlab.").split(".")
    try:
        obj = importlib.import_module("rotorlab." + parts[0])
    except ImportError:
        return False
    for part in parts[1:]:
        if hasattr(obj, part):
            obj = getattr(obj, part)
            continue
        if not hasattr(obj, "__path__"):            # not a package: no submodule to try
            return False
        try:
            obj = importlib.import_module(f"{obj.__name__}.{part}")
        except ImportError:
            return False
    return True


def missing_code_names(text: str) -> list[str]:
    """``rotorlab.<module>.<name>`` spans (``rotorlab.`` optional) that name nothing.
    Dotted spans whose first part is not one of rotorlab's modules (scenario keys such as
    ``model.variant``, file names such as ``metrics.json``) are not code names."""
    top = _rotorlab_top_names()
    problems = []
    for span in code_spans(text):
        m = _DOTTED.match(span)
        if not m or span.rsplit(".", 1)[1] in _EXTENSIONS:
            continue
        if not span.startswith("rotorlab.") and m.group(1) not in top:
            continue
        if not resolve(span):
            problems.append(f"`{span}`: no such module, function or attribute in rotorlab")
    return problems


_TEST_REF = re.compile(r"^(tests/test_\w+\.py)::(test_\w+)$")
_BARE_TEST = re.compile(r"^test_\w+$")


def cited_tests(text: str) -> list[tuple[str | None, str]]:
    """``(file, name)`` of every test named in backticks; ``file`` is None for a bare
    name."""
    out: list[tuple[str | None, str]] = []
    for span in code_spans(text):
        m = _TEST_REF.match(span)
        if m:
            out.append((m.group(1), m.group(2)))
        elif _BARE_TEST.match(span):
            out.append((None, span))
    return out


def missing_tests(text: str, bare_home: Path | None) -> list[str]:
    """Named tests that do not exist. A bare name must be in ``bare_home`` (or, when that is
    None, in some tests/test_*.py)."""
    problems = []
    every = {p: names_of_tests(p) for p in sorted((ROOT / "tests").glob("test_*.py"))}
    for file, name in cited_tests(text):
        if file is not None:
            path = ROOT / file
            if path not in every:
                problems.append(f"`{file}::{name}`: no such test file")
            elif name not in every[path]:
                problems.append(f"`{file}::{name}`: no such test in {file}")
        elif bare_home is not None:
            if name not in names_of_tests(bare_home):
                problems.append(f"`{name}`: no such test in {bare_home.relative_to(ROOT)}")
        elif not any(name in names for names in every.values()):
            problems.append(f"`{name}`: no such test in tests/")
    return problems


def erratum_rows_without_test(text: str) -> list[str]:
    """Rows of the errata tables (sections "Paper 1" and "Paper 2") whose last column names
    no test."""
    problems, section = [], ""
    for line in strip_fences(text).split("\n"):
        if line.startswith("## "):
            section = line[3:].strip()
        if section not in ("Paper 1", "Paper 2") or not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0] in ("where", "") or set(cells[0]) <= set("-: "):
            continue                                # header or separator row
        if not cited_tests(cells[-1]):
            problems.append(f"{section}, row {cells[0]!r}: no test named")
    return problems


# --------------------------------------------------------------------------- the pages


def test_docs_has_the_conventions_equations_and_errata_pages():
    assert {"conventions.md", "equations.md", "errata.md"} <= {p.name for p in DOCS}


@pytest.mark.parametrize("page", PAGES, ids=_PAGE_IDS)
def test_page_points_at_nothing_outside_the_repository(page):
    assert outside_references(page.read_text()) == []


@pytest.mark.parametrize("page", PAGES, ids=_PAGE_IDS)
def test_every_relative_link_leads_to_a_file_of_the_repository(page):
    assert broken_links(page.read_text(), page) == []


@pytest.mark.parametrize("page", PAGES, ids=_PAGE_IDS)
def test_every_path_in_backticks_exists_in_the_repository(page):
    assert missing_paths(page.read_text(), page) == []


@pytest.mark.parametrize("page", PAGES, ids=_PAGE_IDS)
def test_every_rotorlab_name_cited_exists(page):
    assert missing_code_names(page.read_text()) == []


@pytest.mark.parametrize("page", PAGES, ids=_PAGE_IDS)
def test_every_test_named_exists(page):
    home = ERRATA_TESTS if page == ERRATA else None
    assert missing_tests(page.read_text(), home) == []


def test_errata_gives_a_test_for_every_erratum():
    text = ERRATA.read_text()
    assert erratum_rows_without_test(text) == []
    assert len(cited_tests(text)) > 20


def test_errata_names_every_test_of_test_errata():
    named = {name for file, name in cited_tests(ERRATA.read_text())
             if file in (None, "tests/test_errata.py")}
    assert sorted(names_of_tests(ERRATA_TESTS) - named) == []


# --------------------------------------------------------------------------- the checks


def test_each_check_fails_on_a_page_that_breaks_it():
    page = ROOT / "docs" / "made-up.md"
    bad = "\n".join([
        "See `shared/design/NOTES.md` and [the notes](../../elsewhere/notes.md).",
        "Data in /work/data, a cache in ~/.cache, a site at https://example.org.",
        "A link to [nothing](nothing.md) and to [a heading](conventions.md#no-such-heading).",
        "Files `tests/test_nowhere.py` and `src/rotorlab/nowhere/`; `../outside.txt`.",
        "Code `rotorlab.frames.no_such_function` and `geometry.no_such_matrix`.",
        "Tests `tests/test_errata.py::test_no_such_test` and `test_not_there_either`.",
        "## Paper 1",
        "| where | printed | rotorlab | test |",
        "| --- | --- | --- | --- |",
        "| eq. 99 | x | y | none |",
    ])
    assert len(outside_references(bad)) == 4            # shared/, absolute, home, URL
    assert len(broken_links(bad, page)) == 3
    assert len(missing_paths(bad, page)) == 4
    assert len(missing_code_names(bad)) == 2
    assert len(missing_tests(bad, ERRATA_TESTS)) == 2
    assert len(erratum_rows_without_test(bad)) == 1
    good = ("`tests/test_errata.py::test_erratum_p1_eq5_rotation_printed_not_orthogonal`, "
            "`rotorlab.frames.skew`, `geometry.rotor_wrench`, `model.variant`, `dTheta/dt`, "
            "`metrics.json`, `docs/*.md`, [errata](errata.md#paper-2)")
    assert outside_references(good) == []
    assert broken_links(good, page) == []
    assert missing_paths(good, page) == []
    assert missing_code_names(good) == []
    assert missing_tests(good, ERRATA_TESTS) == []
