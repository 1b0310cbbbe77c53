"""mkdocs hook: the pages that are generated rather than written, so that each text has one
copy.

* ``scenario-keys.md``: ``rotorlab.scenarios.keys.reference_markdown()``, from the
  declarations that loading and validation use;
* ``quickstart.md`` and ``results.md``: the README's "Quick start" section, and its results
  and comparison tables (between the ``results:``/``comparison:`` begin and end markers),
  links into ``docs/`` rewritten for the site;
* ``performance.md``: ``benchmarks/README.md``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]


def _section(text: str, heading: str) -> str:
    """The markdown from ``## heading`` to the next ``## `` heading, heading included."""
    start = text.index(f"\n## {heading}\n") + 1
    end = text.find("\n## ", start + 3)
    return text[start:end if end >= 0 else len(text)]


def _for_site(md: str) -> str:
    """README markdown as a page of the site: one level up for headings, links into docs/
    made relative to the site, links to other repository files shown as code."""
    md = re.sub(r"^(#+) ", lambda m: m.group(1)[:-1] + " " if len(m.group(1)) > 1 else "# ",
                md, flags=re.M)
    md = re.sub(r"\]\(docs/", "](", md)
    return md


def pages() -> dict[str, str]:
    """Generated page name -> markdown."""
    from rotorlab.scenarios.keys import reference_markdown

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    results = readme[readme.index("<!-- results:begin -->"):
                     readme.index("<!-- results:end -->")]
    compared = readme[readme.index("<!-- comparison:begin -->"):
                      readme.index("<!-- comparison:end -->")]
    bench = (ROOT / "benchmarks" / "README.md").read_text(encoding="utf-8")
    return {
        "scenario-keys.md": reference_markdown(),
        "quickstart.md": _for_site(_section(readme, "Quick start")),
        "results.md": "# Results\n\nEvery number comes from `make results` (`python -m "
                      "rotorlab.analysis.results --markdown`), and the test suite checks "
                      "that the README's table is what the code gives.\n\n"
                      + results.split("\n", 1)[1]
                      + "\n## Controllers compared\n\nFrom `python -m rotorlab.studies.tables`"
                      " (through `rotorlab compare`), checked by the test suite the same "
                      "way.\n\n" + compared.split("\n", 1)[1],
        "performance.md": re.sub(r"^# Benchmarks", "# Performance", bench, count=1),
    }


def on_files(files: Files, config: Any) -> Files:
    for name, text in pages().items():
        files.append(File.generated(config, name, content=text))
    return files
