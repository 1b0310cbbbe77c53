"""A run's output folder as one self-contained HTML page (``rotorlab report``):
``OUT_DIR/report.html``, next to the run's files.

The page holds the run's status, its metrics table (``metrics.json``), its scenario
(``scenario.toml``, as written) and interactive plots of the figures of
``analysis.plots.figures``: position, attitude, actuators, 3D path, tracking errors and the
allocation's status. The plots are plotly's (the optional ``report`` extra), with plotly's
JavaScript embedded once in the page: it opens offline, from ``file://``, and loads nothing
from anywhere. Units as in the run's files (SI; angles in the plots in degrees; world NED,
the 3D path with altitude ``-z`` up).

Each kind of output folder (``analysis.rundir.output_kind``) has its builder in
:data:`BUILDERS`, which returns the page's title and sections; the page around them is the
same for every kind. A Monte Carlo or sweep folder's page holds its ``summary.json`` as
tables and its figures; a comparison's, its table and its overlays; their figures are the
folder's own PNGs, embedded in the page as data (so it stays one offline file).
"""

from __future__ import annotations

import html
import json
import math
import os
import webbrowser
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import ConfigError
from .output import replacing
from .plots import PATH_LABELS, Figure, figures

MAX_POINTS = 4000
"""Most points a plotted line keeps (a longer recording is thinned by a whole stride, its
last sample kept), so that a long run's page stays a few MB."""

PLOT_CLASS = "rotorlab-plot"
"""HTML class of each plot's container (one per figure)."""

_PLOTLY_MISSING = "rotorlab report needs plotly: pip install 'rotorlab[report]'"


@dataclass
class Page:
    """What a builder returns: the title, a status line and the sections, each a heading
    and its HTML (escaped already), and the figures to plot."""

    title: str
    status: str
    sections: list[tuple[str, str]]
    figures: list[Figure]


# ----------------------------------------------------------------------------- pieces


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v) or "-"
    return str(v)


def metrics_tables(metrics: dict[str, Any]) -> str:
    """``metrics.json`` as HTML tables, units as in the file (SI: m and rad per axis,
    ``_deg`` keys in degrees): its single values and its groups of single values as
    key-value rows (``tracking.position_rmse_m``), and groups that share their keys with
    another group (the per-axis ``x`` ... ``psi``) as one table, a row per group."""
    scalar = {k: v for k, v in metrics.items() if not isinstance(v, dict)}
    flat = {k: v for k, v in metrics.items() if isinstance(v, dict)
            and not any(isinstance(x, dict) for x in v.values())}
    shapes = Counter(tuple(v) for v in flat.values())
    rows = dict(scalar)
    tables: dict[tuple[str, ...], dict[str, dict[str, Any]]] = {}
    for k, v in flat.items():
        if shapes[tuple(v)] > 1:
            tables.setdefault(tuple(v), {})[k] = v
        else:
            rows.update({f"{k}.{kk}": vv for kk, vv in v.items()})
    deeper = {k: v for k, v in metrics.items() if isinstance(v, dict) and k not in flat}

    def cell(v: Any, tag: str = "td") -> str:
        return f"<{tag}>{html.escape(_fmt(v))}</{tag}>"

    out = ["<table class='metrics'><tbody>"]
    out += [f"<tr>{cell(k, 'th')}{cell(v)}</tr>" for k, v in rows.items()]
    out.append("</tbody></table>")
    for cols, groups in tables.items():
        out.append("<table class='metrics'><thead><tr><th></th>"
                   + "".join(cell(c, "th") for c in cols) + "</tr></thead><tbody>")
        out += [f"<tr>{cell(k, 'th')}" + "".join(cell(v[c]) for c in cols) + "</tr>"
                for k, v in groups.items()]
        out.append("</tbody></table>")
    for k, v in deeper.items():
        out.append(f"<h3>{html.escape(k)}</h3><pre>{html.escape(json.dumps(v, indent=1))}</pre>")
    return "\n".join(out)


def _thin(a: np.ndarray | None, stride: int) -> list[float] | None:
    if a is None:
        return None
    a = np.asarray(a, dtype=np.float64)
    keep = a[::stride] if stride > 1 else a
    if stride > 1 and (len(a) - 1) % stride:
        keep = np.append(keep, a[-1])
    # JSON has no NaN; plotly draws None as a gap
    return [None if not math.isfinite(x) else x for x in keep.tolist()]


def plotly_figure(spec: Figure) -> Any:
    """The plotly figure of a ``Figure`` (shared x axis for stacked panels; 3D with
    ``PATH_LABELS``), every line thinned to at most ``MAX_POINTS`` points."""
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError as e:
        raise ImportError(_PLOTLY_MISSING) from e
    n = max((len(s.x) for p in spec.panels for s in p.series), default=1)
    stride = max(1, -(-n // MAX_POINTS))
    height = int(110 * spec.size[1])
    if spec.three_d:
        fig = go.Figure()
        for s in spec.panels[0].series:
            fig.add_trace(go.Scatter3d(x=_thin(s.x, stride), y=_thin(s.y, stride),
                                       z=_thin(s.z, stride), mode="lines", name=s.label,
                                       line={"dash": "dash" if s.dashed else "solid"}))
        # equal scales on the three axes (a cube around the lines), as the path flies
        pts = np.array([np.concatenate([np.asarray(getattr(s, c), dtype=np.float64)
                                        for s in spec.panels[0].series]) for c in "xyz"])
        pts = pts[:, np.all(np.isfinite(pts), axis=0)]
        lo, hi = (pts.min(axis=1), pts.max(axis=1)) if pts.size else (np.zeros(3),) * 2
        half = 0.55 * max(float(np.max(hi - lo)), 1.0)
        mid = 0.5 * (lo + hi)
        scene = {f"{c}axis": {"title": {"text": label}, "range": [m - half, m + half]}
                 for c, label, m in zip("xyz", PATH_LABELS, mid)}
        fig.update_layout(scene={**scene, "aspectmode": "cube"})
    else:
        rows = len(spec.panels)
        fig = make_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=0.04)
        for r, panel in enumerate(spec.panels, start=1):
            for s in panel.series:
                fig.add_trace(go.Scatter(x=_thin(s.x, stride), y=_thin(s.y, stride),
                                         mode="lines", name=s.label,
                                         line={"dash": "dash" if s.dashed else "solid"}),
                              row=r, col=1)
            fig.update_yaxes(title_text=panel.ylabel, row=r, col=1)
        fig.update_xaxes(title_text=spec.xlabel, row=rows, col=1)
    fig.update_layout(title=spec.title, height=height, margin={"l": 70, "r": 20, "t": 50,
                                                               "b": 40},
                      template="plotly_white")
    return fig


# ----------------------------------------------------------------------------- builders


def _run_page(out_dir: str) -> Page:
    from .rundir import load_run, read_metrics

    res = load_run(out_dir)
    metrics = read_metrics(out_dir)
    toml = Path(out_dir, "scenario.toml").read_text(encoding="utf-8")
    status = f"{metrics.get('status', res.status.label)}: {metrics.get('message', '')}"
    units = ("<p>As in <code>metrics.json</code>: SI units, the per-axis errors in m for x, "
             "y, z and in rad for phi, theta, psi; keys ending in <code>_deg</code> in "
             "degrees.</p>")
    sections = [("Metrics", units + metrics_tables(metrics)),
                ("Scenario", f"<pre class='scenario'>{html.escape(toml)}</pre>")]
    return Page(f"rotorlab report: {res.scenario.name}", status, sections,
                figures(res, allocation=True))


def _images(out_dir: str, names: list[str]) -> str:
    """The folder's PNGs as ``<img>`` elements with their bytes inside (base64)."""
    import base64

    out = []
    for name in names:
        data = base64.b64encode(Path(out_dir, name).read_bytes()).decode("ascii")
        out.append(f"<figure class='{PLOT_CLASS}' data-figure='{html.escape(name)}'>"
                   f"<img alt='{html.escape(name)}' src='data:image/png;base64,{data}'>"
                   f"<figcaption>{html.escape(name)}</figcaption></figure>")
    return "\n".join(out)


def _pngs(out_dir: str) -> list[str]:
    return sorted(n for n in os.listdir(out_dir) if n.endswith(".png"))


def _study_page(out_dir: str) -> Page:
    summary = json.loads(Path(out_dir, "summary.json").read_text(encoding="utf-8"))
    rate = summary.get("success_rate")
    status = (f"{summary.get('study', 'study')} of {summary.get('scenario', '?')}: "
              f"{summary.get('vehicles', '?')} vehicles, success rate "
              f"{_fmt(rate)}")
    units = ("<p>As in <code>summary.json</code>: percentiles over the vehicles whose run "
             "completed, each metric in its unit (<code>docs/montecarlo.md</code>); every "
             "vehicle's row is in <code>vehicles.csv</code>.</p>")
    groups = {k: summary[k] for k in ("metrics", "parameters", "grid") if isinstance(
        summary.get(k), dict)}
    top = {k: v for k, v in summary.items() if k not in groups}
    sections = [("Summary", units + metrics_tables(top))]
    sections += [(k.capitalize(), metrics_tables(v)) for k, v in groups.items() if v]
    sections.append(("Figures", _images(out_dir, _pngs(out_dir))))
    return Page(f"rotorlab report: {summary.get('scenario', '')} "
                f"{summary.get('study', '')}", status, sections, [])


def _compare_page(out_dir: str) -> Page:
    import csv

    with open(os.path.join(out_dir, "comparison.csv"), encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    head, body = (rows[0], rows[1:]) if rows else ([], [])
    table = ["<table class='metrics'><thead><tr>"
             + "".join(f"<th>{html.escape(c)}</th>" for c in head) + "</tr></thead><tbody>"]
    table += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
              for r in body]
    table.append("</tbody></table>")
    md = Path(out_dir, "comparison.md").read_text(encoding="utf-8")
    skipped = [ln for ln in md.splitlines() if ln.startswith("skipped ")]
    notes = "".join(f"<p>{html.escape(ln)}</p>" for ln in skipped)
    sections = [("Comparison", "<p>SI units as each column says "
                 "(<code>comparison.csv</code>).</p>" + "\n".join(table) + notes),
                ("Figures", _images(out_dir, _pngs(out_dir)))]
    return Page("rotorlab report: comparison",
                f"{len(body)} controllers flown, {len(skipped)} skipped", sections, [])


BUILDERS: dict[str, Callable[[str], Page]] = {"run": _run_page, "study": _study_page,
                                              "compare": _compare_page}
"""The page builder of each kind of output folder (``analysis.rundir.output_kind``)."""


_STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1100px; color: #222; }
table.metrics { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 90%; }
table.metrics th, table.metrics td { border: 1px solid #ccc; padding: 2px 8px;
  text-align: left; }
pre.scenario { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 85%; }
.status { font-weight: bold; }
"""


def render_page(page: Page) -> str:
    """The whole HTML page of ``page``: the sections, then one plot per figure, with
    plotly's JavaScript inlined once (nothing loaded from elsewhere)."""
    try:
        from plotly.offline import get_plotlyjs
    except ImportError as e:
        raise ImportError(_PLOTLY_MISSING) from e
    plots = []
    for spec in page.figures:
        fig = plotly_figure(spec)
        div = fig.to_html(full_html=False, include_plotlyjs=False, include_mathjax=False,
                          div_id=f"plot-{spec.name}",
                          config={"displaylogo": False, "responsive": True})
        plots.append(f"<section class='{PLOT_CLASS}' data-figure='{html.escape(spec.name)}'>"
                     f"{div}</section>")
    body = "\n".join(f"<h2>{html.escape(h)}</h2>\n{content}" for h, content in page.sections)
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>{html.escape(page.title)}</title><style>{_STYLE}</style>"
            f"<script type='text/javascript'>{get_plotlyjs()}</script></head><body>"
            f"<h1>{html.escape(page.title)}</h1>"
            f"<p class='status'>{html.escape(page.status)}</p>\n{body}\n"
            + (f"<h2>Plots</h2>\n" + "\n".join(plots) if plots else "")
            + "\n</body></html>\n")


def report(out_dir: str, *, open_browser: bool = False) -> str:
    """Write ``OUT_DIR/report.html``, one self-contained HTML page of the output folder
    ``out_dir`` (see the module's description), and return its path; ``open_browser``
    opens it in the default web browser. A folder that is not a run's output raises
    ``ConfigError``; without plotly, ``ConfigError`` naming the extra to install."""
    from .rundir import output_kind

    kind = output_kind(out_dir)
    try:
        import plotly  # noqa: F401
    except ImportError:
        raise ConfigError("rotorlab report", "plotly", _PLOTLY_MISSING) from None
    text = render_page(BUILDERS[kind](out_dir))
    path = os.path.join(out_dir, "report.html")
    with replacing(path, "the report") as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    if open_browser:
        webbrowser.open(Path(path).resolve().as_uri())
    return path
