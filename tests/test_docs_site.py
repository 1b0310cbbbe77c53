"""The documentation site builds in strict mode (`make docs`), and its scenario file reference
(``rotorlab.scenarios.keys``, also ``rotorlab keys``) lists exactly the keys that loading
accepts, with the units, defaults and allowed values that the configs and their validation
declare."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import rotorlab as rl
from rotorlab import config as cfg
from rotorlab.control.lqr import LQRConfig
from rotorlab.control.smc import SMC_MODES, SMCConfig
from rotorlab.disturbances.wrench import FRAMES
from rotorlab.errors import ConfigError
from rotorlab.geometry import LAYOUTS
from rotorlab.layout import ROTOR_MODELS, SERVO_MODELS
from rotorlab.params import MODEL_VARIANTS, UNITS, ModelOptions
from rotorlab.scenarios import keys as K
from rotorlab.scenarios import scenario as scn
from rotorlab.scenarios.objects import Limits, Metrics

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sections() -> dict[str, K.Section]:
    return {s.title: s for s in K.sections()}


def _key_names(s: K.Section) -> list[str]:
    return [k.key for k in s.keys]


def _flatten(table: dict, prefix: str = "") -> set[str]:
    out = set()
    for k, v in table.items():
        if isinstance(v, dict):
            out |= _flatten(v, f"{prefix}{k}.")
        else:
            out.add(prefix + k)
    return out


def test_top_level_keys_are_the_readers(sections) -> None:
    assert _key_names(sections["Top level"]) == list(scn._TOP)


def test_every_key_a_written_scenario_holds_is_documented(sections) -> None:
    # scenario.toml holds every setting of a run; each of its keys must be in the reference,
    # under the section of its table (the controller's, reference's and disturbances' by type)
    for name in rl.builtin_names():
        sc = rl.load_scenario(name)
        tables = scn.resolved_tables(sc)
        for table, value in tables.items():
            if table in ("vehicle", "disturbances") or not isinstance(value, dict):
                continue
            if table in ("controller", "reference"):
                title = f'[{table}] type = "{value["type"]}"'
                value = {k: v for k, v in value.items() if k != "type"}
            elif table == "vehicle_overrides":
                title = "[vehicle_overrides]"
                value = {f"vehicle_overrides.{k}": v for k, v in value.items()}
            else:
                title = f"[{table}]"
            assert _flatten(value) <= set(_key_names(sections[title])), (name, table)


def _scenario_with(tmp_path: Path, title: str, key: str, value: str) -> Path:
    """A copy of tilt-stabilize with ``key`` of the table ``title`` set to ``value``."""
    m = re.match(r'(\[+)(\w+)\]+(?: type = "(\w+)")?', title)
    assert m, title
    brackets, table, kind = m.groups()
    lines = ['base = "tilt-stabilize"', 'name = "t"']
    head, _, leaf = key.rpartition(".")
    if table == "vehicle_overrides":
        head, leaf = "", key.split(".", 1)[-1]
    if len(brackets) == 2:
        lines += [f"[[{table}]]", f'type = "{kind}"']
    else:
        lines += [f"[{table}]"] + ([f'type = "{kind}"'] if kind else [])
    if head:
        lines += [f"[{table}.{head}]"]
    lines += [f"{leaf} = {value}"]
    f = tmp_path / "s.toml"
    f.write_text("\n".join(lines) + "\n")
    return f


def test_every_documented_key_is_accepted(sections, tmp_path: Path) -> None:
    # each documented key, set alone in a copy of a built-in scenario, is not an unknown key
    # (its value may be refused: a string where a number belongs is fine for this check),
    # and a key that is not documented is
    checked = 0
    for title, s in sections.items():
        if title.startswith(("Top level", "[vehicle]")):
            continue
        for k in s.keys + (K.Key("not_a_key", "", "", "", "", ""),):
            f = _scenario_with(tmp_path, title, k.key, '"x"')
            try:
                scn.load_scenario(str(f))
                problem = ""
            except ConfigError as e:
                problem = e.problem
            assert ("unknown key" in problem) == (k.key == "not_a_key"), (title, k.key,
                                                                          problem)
            checked += 1
    assert checked > 60


def test_documented_defaults_load_back(sections) -> None:
    # a table written from the documented defaults loads into the config's defaults
    for title, cls in (("[model]", ModelOptions), ("[limits]", Limits),
                       ("[metrics]", Metrics), ('[controller] type = "smc"', SMCConfig),
                       ('[controller] type = "lqr"', LQRConfig)):
        table: dict = {}
        for k in sections[title].keys:
            if k.default == "none":
                continue
            v = k.default.strip('"')
            value = (v == "true" if v in ("true", "false") else v if k.default.startswith('"')
                     else [float(e) for e in v.strip("[]").split(",")] if v.startswith("[")
                     else float(v))
            *heads, leaf = k.key.split(".")
            t = table
            for h in heads:                    # a sub-table's keys: gains.k
                t = t.setdefault(h, {})
            t[leaf] = value
        assert cfg.from_table(cls, table, "test") == cls(), title


def test_allowed_values_are_what_validation_accepts(sections) -> None:
    def allowed(title: str, key: str) -> str:
        return {k.key: k.allowed for k in sections[title].keys}[key]

    def quoted(names) -> str:
        return " or ".join(f'"{n}"' for n in names)

    assert allowed("[model]", "variant") == quoted(MODEL_VARIANTS)
    assert allowed("[model]", "rotor_model") == quoted(ROTOR_MODELS)
    assert allowed("[model]", "servo_model") == quoted(SERVO_MODELS)
    assert allowed('[controller] type = "smc"', "mode") == quoted(SMC_MODES)
    assert allowed('[[disturbances]] type = "wrench"', "frame") == quoted(FRAMES)
    assert allowed("[limits]", "rotor_saturation") == quoted(("clip", "fail"))
    assert allowed("[vehicle] (a preset file, or the scenario's inline vehicle table)",
                   "vehicle.layout") == quoted(LAYOUTS)
    # the sign each number's validation asks for: checked here against the configs directly
    for title, cls, key in (("[metrics]", Metrics, "settle_band"),
                            ("[limits]", Limits, "flip_deg"),
                            ("[metrics]", Metrics, "tracking_start")):
        field = key.removesuffix("_deg")
        neg, zero = (_raises(cls, field, -1.0), _raises(cls, field, 0.0))
        word = allowed(title, key).split(",")[0]
        assert word == ("number > 0" if zero else "number >= 0" if neg else "any number")
    assert allowed("[initial]", "rotor_speed") == '"hover", or number >= 0'


def _raises(cls: type, field: str, value: float) -> bool:
    try:
        cls(**{field: value})
    except ConfigError:
        return True
    return False


def test_units_are_the_declared_ones(sections) -> None:
    veh = sections["[vehicle] (a preset file, or the scenario's inline vehicle table)"]
    for k in veh.keys:
        name = k.key.split(".", 1)[1]
        assert k.unit == UNITS.get(name, ""), k
    rows = {r["key"]: r for r in cfg.describe(Limits)}
    for k in sections["[limits]"].keys:
        assert k.unit == rows[k.key]["unit"]


def test_keys_command_prints_the_reference(capsys) -> None:
    from rotorlab import cli

    assert cli.main(["keys"]) == 0
    out = capsys.readouterr().out
    assert out.strip() == K.reference_markdown().strip()
    assert len(re.findall(r"^\| `", out, flags=re.M)) == sum(
        len(s.keys) for s in K.sections())


def test_site_builds_in_strict_mode(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d",
                        str(site)], cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"})
    assert r.returncode == 0, r.stdout + r.stderr
    for page in ("install", "quickstart", "scenario-keys", "conventions", "equations",
                 "errata", "controllers", "extending", "results", "performance", "api"):
        assert (site / page / "index.html").is_file(), page
    keys_html = (site / "scenario-keys" / "index.html").read_text()
    for s in K.sections():
        for k in s.keys:
            assert f"<code>{k.key}</code>" in keys_html, k.key
    results = (site / "results" / "index.html").read_text()
    assert "tilt-stabilize" in results and "smc-attitude" in results
    api = (site / "api" / "index.html").read_text()
    assert 'id="rotorlab.sim.simulate.simulate"' in api
    shutil.rmtree(site)
