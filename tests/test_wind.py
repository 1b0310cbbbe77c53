"""``--wind`` specs (``rotorlab.studies.wind``): what each maps to, a Monte Carlo with them
from Python and from the command line, and their bad input (one line, exit 2)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import cli
from rotorlab.errors import ConfigError
from rotorlab.studies.wind import with_wind

SC = dataclasses.replace(rl.load_scenario("tilt-stabilize"), duration=0.3)


def test_each_model_maps_to_the_disturbance_configs():
    sc = with_wind(SC, ["constant:north=-3,east=1", "gust:down=2,start=0.1,duration=0.2",
                        "dryden:intensity=0.5,heading_deg=90,drag=0.25"], seed=9)
    dryden, aero = sc.disturbances
    assert aero == rl.Aero(body_linear=(0.25,) * 3, wind=(-3.0, 1.0, 0.0),
                           gust=(0.0, 0.0, 2.0), gust_start=0.1, gust_duration=0.2)
    assert dryden == rl.Dryden(intensity=0.5, heading=math.radians(90.0), seed=9)
    # an aero disturbance of the scenario keeps its drag; keys not given keep its values
    own = dataclasses.replace(SC, disturbances=(rl.Aero(body_quadratic=(0.1,) * 3,
                                                        wind=(1.0, 2.0, 3.0)),))
    (aero,) = with_wind(own, "constant:down=0").disturbances
    assert aero.body_quadratic == (0.1,) * 3 and aero.wind == (1.0, 2.0, 0.0)
    assert with_wind(SC, "dryden:seed=4,drag=1").disturbances[0].seed == 4


def test_a_monte_carlo_with_wind_flies_it():
    vary = {"mass": "uniform:rel:0:0"}
    calm = rl.montecarlo(SC, 3, vary=vary, progress=False, wind="constant:drag=0.5")
    windy = rl.montecarlo(SC, 3, seed=2, vary=vary, progress=False,
                          wind=["dryden:intensity=2,drag=0.5"])
    assert windy.summary["wind"] == ["dryden:intensity=2,drag=0.5"]
    assert windy.scenario.disturbances[0].seed == 2          # the study's seed
    assert np.all(windy.table["position_rmse_m"] != calm.table["position_rmse_m"])
    assert len(set(windy.table["position_rmse_m"])) == 3    # a stream per vehicle


def test_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "mc"
    assert cli.main(["montecarlo", "tilt-stabilize", "--duration", "0.3", "--n", "2",
                     "--vary", "mass=normal:rel:0.01", "--wind",
                     "dryden:intensity=1,seed=3,drag=0.3", "--no-plots",
                     "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["wind"] == ["dryden:intensity=1,seed=3,drag=0.3"]
    assert summary["success_rate"] == 1.0


@pytest.mark.parametrize("wind, key", [
    ("hurricane:speed=3", "hurricane"),
    ("dryden:intensity=-1,drag=0.1", "dryden.intensity"),
    ("dryden:intensity=1", "dryden"),                 # no aero, no drag=
    ("gust:duration=0,drag=0.1", "gust.duration"),
    ("constant:speed=3,drag=0.1", "constant.speed"),
    ("constant:north=x,drag=0.1", "constant.north"),
    ("dryden:seed=1.5,drag=0.1", "dryden.seed"),
])
def test_bad_wind_is_one_line_and_exit_2(wind, key, tmp_path, capsys):
    with pytest.raises(ConfigError) as e:
        with_wind(SC, wind)
    assert e.value.source == "--wind" and e.value.key == key
    code = cli.main(["montecarlo", "tilt-stabilize", "--n", "2", "--vary",
                     "mass=normal:rel:0.01", "--wind", wind, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and f"--wind: {key}:" in err
    assert not (tmp_path / "o").exists()


def test_compare_takes_wind_too(tmp_path, capsys):
    base = ["compare", "tilt-stabilize", "--duration", "0.3", "--controllers", "lqr,lqi",
            "--no-plots"]
    calm = cli.main(base + ["--out", str(tmp_path / "calm")])
    calm_out = capsys.readouterr().out
    assert calm == 0
    assert cli.main(base + ["--wind", "dryden:intensity=2,seed=1,drag=0.5",
                            "--out", str(tmp_path / "w")]) == 0
    assert capsys.readouterr().out.split("files in")[0] != calm_out.split("files in")[0]
    assert cli.main(base + ["--wind", "dryden:intensity=-2,drag=0.5",
                            "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--wind: dryden.intensity:" in err
