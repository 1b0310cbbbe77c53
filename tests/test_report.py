"""``rotorlab report`` and ``rotorlab.report``: one self-contained HTML page beside a run's
files, with the scenario, the metrics and one interactive plot per figure, and nothing
loaded from elsewhere; checked in the HTML itself and in a real headless Chromium (loaded
from ``file://`` with every host name made to fail: no console error, no request but the
page's own, every plot drawn, a screenshot that is not blank).

Chromium is Debian's package, which ``make test`` installs as root when it is missing; where
it cannot be had this file's browser test is skipped and says why.
"""

from __future__ import annotations

import html
import io
import json
import os
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rotorlab as rl
from rotorlab.analysis import plots, report as R

sys.path.insert(0, str(Path(__file__).resolve().parent))
from headless_chromium import Chromium, find_chromium  # noqa: E402
from cli_call import call  # noqa: E402

FIGURES = ("position", "attitude", "rotors", "path3d", "errors", "allocation")




@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "run"
    res = rl.simulate(rl.load_scenario("tilt-stabilize"), duration=0.5, progress=False)
    res.write(str(out), plots=False)
    return out


@pytest.fixture(scope="module")
def page(run_dir: Path) -> Path:
    path = rl.report(str(run_dir))
    assert path == os.path.join(str(run_dir), "report.html")
    return Path(path)


class Tags(HTMLParser):
    """Every start tag with its attributes, and the text of each script."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.scripts: list[str] = []
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        self._in_script = tag == "script"
        if self._in_script:
            self.scripts.append("")

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts[-1] += data


def test_the_page_has_one_plot_per_figure_and_loads_nothing_from_elsewhere(page, run_dir):
    text = page.read_text(encoding="utf-8")
    p = Tags()
    p.feed(text)
    sections = [a for t, a in p.tags if t == "section" and a.get("class") == R.PLOT_CLASS]
    assert [a["data-figure"] for a in sections] == list(FIGURES)
    # no tag points anywhere: no src, no stylesheet link, no external href
    for tag, attrs in p.tags:
        assert "src" not in attrs, (tag, attrs)
        assert tag != "link", attrs
        href = attrs.get("href") or ""
        assert not href or href.startswith("#"), (tag, attrs)
    # plotly's JavaScript is in the page, once
    assert sum("Plotly" in s and len(s) > 1_000_000 for s in p.scripts) == 1
    # the scenario as written and the metrics as written
    assert html.escape((run_dir / "scenario.toml").read_text()) in text
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert f"{metrics['peak_rotor_speed_rad_s']:.6g}" in text
    assert "settling_time_s" in text and metrics["status"] in text


def test_plots_hold_the_recorded_values_thinned_to_max_points(run_dir):
    from rotorlab.analysis.rundir import load_run

    res = load_run(run_dir)
    specs = {f.name: f for f in plots.figures(res, allocation=True)}
    assert tuple(specs) == FIGURES
    fig = R.plotly_figure(specs["position"])
    np.testing.assert_array_equal(fig.data[0].y, res.position[:, 0])
    assert fig.data[1].line.dash == "dash"               # the reference
    long = plots.Figure("f", "f", [plots.Panel("y", [plots.Series(
        "s", np.arange(10_001.0), np.arange(10_001.0))])])
    y = R.plotly_figure(long).data[0].y
    assert len(y) <= R.MAX_POINTS + 1 and y[0] == 0.0 and y[-1] == 10_000.0
    path = R.plotly_figure(specs["path3d"]).data[0]
    np.testing.assert_array_equal(path.z, -res.position[:, 2])   # altitude up


@pytest.mark.skipif(find_chromium() is None, reason="Chromium is not installed: `make test` "
                    "installs Debian's package as root (apt-get install chromium)")
def test_the_page_in_headless_chromium(page):
    with Chromium(find_chromium()) as browser:
        browser.open(page.resolve().as_uri())
        drawn = browser.evaluate(
            "Promise.all(Array.from(document.querySelectorAll('section.%s .js-plotly-plot'))"
            ".map(d => new Promise(ok => setTimeout(() => ok(!!d._fullLayout && "
            "d.querySelectorAll('.main-svg').length > 0 && d.data.length), 50))))"
            % R.PLOT_CLASS)
        assert len(drawn) == len(FIGURES) and all(drawn), drawn
        assert browser.evaluate("document.querySelectorAll('section.%s').length"
                                % R.PLOT_CLASS) == len(FIGURES)
        browser.evaluate("document.getElementById('plot-position').scrollIntoView()")
        shot = Image.open(io.BytesIO(browser.screenshot())).convert("RGB")
        errors = browser.console_errors()
        urls = browser.requested_urls()
    assert errors == []
    assert urls and all(u.startswith(("file://", "data:", "blob:")) for u in urls), urls
    pixels = np.asarray(shot).reshape(-1, 3)
    assert shot.size[0] >= 800 and len(np.unique(pixels, axis=0)) > 50
    assert (pixels < 200).any(axis=1).mean() > 0.01     # lines and text, not a white page


def test_cli_writes_the_page_and_open_opens_it(run_dir, capsys, monkeypatch):
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url: opened.append(url))
    rc, out, err = call(capsys, "report", str(run_dir), "--open")
    assert (rc, err) == (0, "")
    path = run_dir / "report.html"
    assert out.strip() == str(path) and path.stat().st_size > 1_000_000
    assert opened == [path.resolve().as_uri()]
    assert not [p for p in os.listdir(run_dir) if p.startswith(".")]


def _one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("rotorlab: ") and "Traceback" not in err
    return lines[0]


def test_a_folder_that_is_not_a_run_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    for folder, words in ((tmp_path / "missing", "no such folder"),
                          (tmp_path / "empty", "metrics.json: missing")):
        rc, out, err = call(capsys, "report", str(folder))
        line = _one_line(err)
        assert rc == 2 and out == "" and str(folder) in line and words in line, line
        with pytest.raises(rl.ConfigError) as e:
            rl.report(str(folder))
        assert str(e.value) in line
    assert not (tmp_path / "empty" / "report.html").exists()


def test_without_plotly_the_line_names_the_extra(run_dir, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "plotly", None)     # import plotly fails
    rc, _, err = call(capsys, "report", str(run_dir))
    line = _one_line(err)
    assert rc == 2 and "plotly" in line and "rotorlab[report]" in line


@pytest.fixture(scope="module")
def study_dirs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    from rotorlab.studies.compare import compare

    base = tmp_path_factory.mktemp("studies")
    sc = rl.load_scenario("smc-waypoint").with_values(duration=2.0)
    rl.montecarlo(sc, 16, seed=1, vary={"mass": "uniform:rel:-0.1:0.1"}).write(
        str(base / "mc"))
    compare(sc, "smc,open_loop").write(str(base / "cmp"))
    return {"study": base / "mc", "compare": base / "cmp"}


@pytest.mark.parametrize("kind", ["study", "compare"])
def test_study_and_comparison_folders_have_their_report(study_dirs, kind):
    from rotorlab.analysis.rundir import output_kind

    d = study_dirs[kind]
    assert output_kind(d) == kind
    page = Path(R.report(str(d)))
    text = page.read_text(encoding="utf-8")
    p = Tags()
    p.feed(text)
    imgs = [a for t, a in p.tags if t == "img"]
    pngs = sorted(f.name for f in d.iterdir() if f.suffix == ".png")
    assert [a["alt"] for a in imgs] == pngs and pngs
    import base64

    for a in imgs:              # each figure is the folder's own PNG, inside the page
        assert a["src"].startswith("data:image/png;base64,")
        assert base64.b64decode(a["src"].split(",", 1)[1]) == (d / a["alt"]).read_bytes()
    for tag, attrs in p.tags:   # nothing else points anywhere
        assert tag != "link" and not (attrs.get("src") or "data:").split(":")[0] != "data"
    if kind == "study":
        summary = json.loads((d / "summary.json").read_text())
        assert f"{summary['metrics']['final_position_error_m']['p50']:.6g}" in text
    else:
        assert "skipped open_loop" in text and "<td>smc</td>" in text


@pytest.mark.skipif(find_chromium() is None, reason="Chromium is not installed: `make test` "
                    "installs Debian's package as root (apt-get install chromium)")
def test_a_comparison_report_in_headless_chromium(study_dirs):
    page = Path(R.report(str(study_dirs["compare"])))
    with Chromium(find_chromium()) as browser:
        browser.open(page.resolve().as_uri())
        widths = browser.evaluate(
            "Array.from(document.images).map(i => i.complete ? i.naturalWidth : 0)")
        errors = browser.console_errors()
    assert len(widths) == 3 and all(w > 100 for w in widths), widths
    assert errors == []
