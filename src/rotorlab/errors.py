"""The library's error types. A ``ConfigError`` is bad user input: the CLI prints its one
line (file, key, what is wrong) and exits with code 2.

The line is made safe here, once, so that the CLI and the Python API show the same text:
control characters (a newline in a key, a file name or a value) are escaped so the message
stays one line, and every part is shortened so that an echoed value (a million-element list,
a 300-character path) cannot turn the line into megabytes.
"""

from __future__ import annotations

import unicodedata

LINE_PREFIX = "rotorlab: "
"""What the CLI writes before a message."""

MAX_LINE = 300
"""Longest error line the CLI writes, prefix included (characters, newline excluded)."""

MAX_MESSAGE = MAX_LINE - len(LINE_PREFIX)
"""Longest ``str(ConfigError)``: the line without the CLI's prefix."""

MAX_SOURCE, MAX_KEY = 120, 80
"""Longest source and key inside a message; the problem gets what remains."""

_ELLIPSIS = "..."
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t", "\0": "\\0"}
_LINE_BREAKING = ("Cc", "Cs", "Zl", "Zp")   # controls, lone surrogates, line/para separators


def _escape_char(c: str) -> str:
    if c in _NAMED:
        return _NAMED[c]
    o = ord(c)
    return f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}"


def escape_line(text: str) -> str:
    """``text`` with every control character, lone surrogate (a non-UTF-8 byte of a file
    name) and line or paragraph separator written as a backslash escape (``\\n``,
    ``\\x1b``, ``\\u2028``): what remains prints as one line in any terminal."""
    if text.isprintable():          # fast path; isprintable is False for all we escape
        return text
    return "".join(_escape_char(c) if unicodedata.category(c) in _LINE_BREAKING else c
                   for c in text)


def shorten(text: str, limit: int, *, middle: bool = False) -> str:
    """``text`` escaped to one line and cut to at most ``limit`` characters, ending with
    ``...`` (or with ``...`` in the middle, which keeps a path's file name)."""
    # cut before escaping, so that a 5 MB echo is not escaped character by character
    # (an escape is at most 6 characters)
    if len(text) > 6 * limit:
        text = text[:3 * limit] + text[-3 * limit:] if middle else text[:6 * limit]
    text = escape_line(text)
    if len(text) <= limit:
        return text
    keep = max(limit - len(_ELLIPSIS), 0)
    if middle:
        head = keep // 3
        return text[:head] + _ELLIPSIS + text[len(text) - (keep - head):]
    return text[:keep] + _ELLIPSIS


def one_line(source: str, key: str, problem: str) -> str:
    """``SOURCE: KEY: PROBLEM`` as one line of at most :data:`MAX_MESSAGE` characters."""
    src = shorten(str(source), MAX_SOURCE, middle=True)
    k = shorten(str(key), MAX_KEY, middle=True)
    head = f"{src}: {k}: "
    return head + shorten(str(problem), max(MAX_MESSAGE - len(head), len(_ELLIPSIS)))


class ConfigError(ValueError):
    """Bad input from a user file, preset, ``--set`` or the environment.

    ``str()`` is one line of at most :data:`MAX_MESSAGE` characters, escaped and shortened
    by :func:`one_line`; the attributes ``source``, ``key`` and ``problem`` keep the parts as
    given.
    """

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source, self.key, self.problem = source, key, problem
        super().__init__(one_line(source, key, problem))

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:
        # pickled (e.g. across processes) by its parts, not by the formatted message
        return type(self), (self.source, self.key, self.problem)
