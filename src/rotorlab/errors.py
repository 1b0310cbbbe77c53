"""The library's error types. A ``ConfigError`` is bad user input: the CLI prints its one
line (file, key, what is wrong) and exits with code 2."""

from __future__ import annotations


class ConfigError(ValueError):
    """Bad input from a user file, preset or ``--set``; ``str()`` is one line."""

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source, self.key, self.problem = source, key, problem
        super().__init__(f"{source}: {key}: {problem}")
