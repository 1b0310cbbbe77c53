"""The in-process CLI call the CLI tests share."""

from __future__ import annotations

import pytest

from rotorlab import cli


def call(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """Run ``rotorlab ARGV`` in-process: ``(exit code, stdout, stderr)``."""
    try:
        rc = cli.main(list(argv))
    except SystemExit as e:
        rc = int(e.code) if e.code is not None else 0
    out, err = capsys.readouterr()
    return rc, out, err
