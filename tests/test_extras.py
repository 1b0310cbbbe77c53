"""The test extra is installed: every external check in this suite (quadprog's QP, the
python-control references, pandas and pyarrow, gymnasium, dask, the docs site) imports its
library with ``pytest.importorskip``, so without the extra those tests would be skipped, not
failed, and a green run would hide that they never ran. ``make test`` installs
``.[test]``; this fails, with the missing ones named, where that did not happen."""

from __future__ import annotations

import importlib.metadata
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.version import Version

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"


def test_every_test_requirement_is_installed_at_its_lower_bound():
    extras = tomllib.loads(PYPROJECT.read_text())["project"]["optional-dependencies"]
    requirements = [Requirement(r) for r in extras["test"]]
    assert any(r.name == "quadprog" for r in requirements)
    problems = []
    for r in requirements:
        try:
            have = importlib.metadata.version(r.name)
        except importlib.metadata.PackageNotFoundError:
            problems.append(f"{r.name}: not installed")
            continue
        if not r.specifier.contains(Version(have), prereleases=True):
            problems.append(f"{r.name}: {have} installed, {r.specifier} wanted")
    assert not problems, ("the test extra is incomplete (pip install -e '.[test]'): "
                          + "; ".join(problems))
