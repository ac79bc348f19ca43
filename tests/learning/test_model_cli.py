"""`cegis model fit|show|plot` on run folders: a hand-made one, and a real short campaign."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from fake_runs import lane_run
from learning_helpers import ROOT

from cegis.cli import main
from cegis.runtime.falsify.store import Store


def _scenario_copy(folder: Path, horizon: str = "4 s") -> Path:
    """scenarios/lane.scn with its import made absolute (and another horizon if asked)."""
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{ROOT / "specs" / "lane.mtl"}"')
    text = text.replace("terminate after 4 s", f"terminate after {horizon}")
    path = folder / "lane.scn"
    path.write_text(text)
    return path


@pytest.fixture
def run_dir(tmp_path) -> Path:
    """A run folder as `cegis falsify` writes it (tests/fake_runs.py)."""
    return lane_run(tmp_path / "run", _scenario_copy(tmp_path))


def test_fit_show_and_plot_a_run(run_dir, tmp_path, capsys):
    model = tmp_path / "model.json"
    assert main(["model", "fit", str(run_dir), "--out", str(model)]) == 0
    out = capsys.readouterr().out
    assert (
        "d_hat = nominal + E(d + 6 * sin(theta), theta)" in out
        and "cluster 1" in out
        and "error from" in out
    )
    record = json.loads(model.read_text())
    assert record["format"] == "cegis-error-model" and record["runs"] == [str(run_dir)]
    assert record["data"] == {
        "traces": 8,
        "points": {"d_hat": 240},
        "no_detection": {"d_hat": 0},
        "include_safe": False,
    }

    assert main(["model", "show", str(model), "--against", str(run_dir)]) == 0
    out = capsys.readouterr().out
    assert "d_hat: 240 of 240 samples inside h_M (100.0%)" in out
    assert "theta in [" in out and " rad" in out  # domain boxes in the states' units
    assert re.search(r"d \+ 6 \* sin\(theta\) in \[\S+, \S+\] m,", out)  # and the features'

    assert main(["model", "show", str(model), "--json", "--against", str(run_dir)]) == 0
    shown = json.loads(capsys.readouterr().out)
    clusters = shown["outputs"]["d_hat"]["clusters"]
    assert clusters and {"domain", "low", "up", "points"} <= set(clusters[0])
    assert shown["outputs"]["d_hat"]["miss_regions"] == []
    assert shown["coverage"]["d_hat"]["inside"] == shown["coverage"]["d_hat"]["total"] == 240

    plots = tmp_path / "plots"
    assert main(["model", "plot", str(model), "--out", str(plots)]) == 0
    pngs = sorted(p.name for p in plots.iterdir())
    assert pngs == ["d_hat_clusters.png", "d_hat_model.png"]
    for name in pngs:
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_changed_scenario_is_noted_and_a_region_flag_counts(run_dir, tmp_path, capsys):
    scenario = Path(json.loads(_config(run_dir))["problem"]["scenario"])
    scenario.write_text(scenario.read_text() + "# edited\n")
    model = tmp_path / "model.json"
    assert main(["model", "fit", str(run_dir), "--out", str(model), "--region", "all"]) == 0
    captured = capsys.readouterr()
    assert "changed since run" in captured.err
    assert json.loads(model.read_text())["learner"]["region"] == "all"


def test_choose_score_picks_the_clusters_by_cross_validation(run_dir, tmp_path, capsys):
    model = tmp_path / "model.json"
    args = ["model", "fit", str(run_dir), "--out", str(model), "--folds", "4", "--choose", "score"]
    assert main(args) == 0
    assert "by the least held-out interval score" in capsys.readouterr().out
    record = json.loads(model.read_text())
    assert record["learner"]["choose"] == "score"
    fit = record["fit"]["d_hat"]
    scores = {int(k): row["score"] for k, row in fit["scores"].items()}
    tried = set(range(1, record["learner"]["max_clusters"] + 1))
    assert set(scores) == tried and fit["clusters"] == min(scores, key=scores.get)
    assert record["held_out"]["d_hat"]["folds"] == 4


def _config(run_dir: Path) -> str:
    with Store(run_dir / "store.sqlite") as store:
        return json.dumps(store.config())


@pytest.mark.parametrize(
    "args, words",
    [
        (["model", "fit", "{tmp}", "--out", "{tmp}/m.json"], "not a run folder"),
        (["model", "fit", "{run}", "--out", "{tmp}/no/m.json"], "no folder"),
        (["model", "show", "{tmp}/missing.json"], "no such model file"),
        (["model", "show", "{bad}"], "not a cegis error model"),
        (["model", "show", "{bad}", "--include-safe"], "needs --against"),
        (["model", "plot", "{bad}", "--out", "{tmp}/p"], "not a cegis error model"),
        (["model", "fit", "{run}"], "--out"),
        (["model", "frobnicate"], "invalid choice"),
        (
            ["model", "fit", "{run}", "--out", "{tmp}/m.json", "--folds", "0"],
            "needs folds 2-20, not folds 0 (or calibrate none)",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(run_dir, tmp_path, capsys, args, words):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something else"}')
    filled = [a.format(tmp=tmp_path, run=run_dir, bad=bad) for a in args]
    assert main(filled) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err and "Traceback" not in err


def test_a_scenario_that_is_gone_asks_for_scenario(run_dir, tmp_path, capsys):
    Path(json.loads(_config(run_dir))["problem"]["scenario"]).unlink()
    assert main(["model", "fit", str(run_dir), "--out", str(tmp_path / "m.json")]) == 2
    assert "pass --scenario" in capsys.readouterr().err
    again = _scenario_copy(tmp_path / "run")
    args = ["model", "fit", str(run_dir), "--out", str(tmp_path / "m.json")]
    assert main([*args, "--scenario", str(again)]) == 0


def test_a_real_campaign_replayed_with_include_safe(tmp_path, capsys):
    """A 1 s lane campaign at 32x24: the safe samples are simulated again, checked against
    their stored robustness, and join the data."""
    scenario = _scenario_copy(tmp_path, "1 s")
    run = tmp_path / "run"
    args = ["falsify", str(scenario), "--controller", "p1=-0.5,p2=-0.8", "--sampler", "random"]
    args += [
        "--budget",
        "6",
        "--seed",
        "8",
        "--workers",
        "1",
        "--camera",
        "32x24",
        "--out",
        str(run),
    ]
    assert main(args) == 1  # counterexamples found
    with Store(run / "store.sqlite") as store:
        samples = store.samples()
    violated = sum(s.violated for s in samples)
    assert 0 < violated < 6, "the seed should give both kinds of traces"
    capsys.readouterr()
    only = tmp_path / "cex.json"
    both = tmp_path / "all.json"
    assert main(["model", "fit", str(run), "--out", str(only), "--region", "all"]) == 0
    assert (
        main(["model", "fit", str(run), "--out", str(both), "--include-safe", "--region", "all"])
        == 0
    )
    counts = [json.loads(p.read_text())["data"] for p in (only, both)]
    assert counts[0]["traces"] == violated and counts[1]["traces"] == 6
    assert counts[1]["points"]["d_hat"] == 6 * 21 and counts[1]["include_safe"]
    coverage = {}
    for name, model in (("only", only), ("both", both)):
        capsys.readouterr()
        shown = ["model", "show", str(model), "--against", str(run), "--include-safe", "--json"]
        assert main(shown) == 0
        coverage[name] = json.loads(capsys.readouterr().out)["coverage"]["d_hat"]
    # A model holds the points it was fitted to (Eq. 3): all of them with --include-safe, at
    # least the counterexamples' without; the safe traces' lie where the data put the cuts.
    assert coverage["both"] == {"inside": 6 * 21, "total": 6 * 21, "run": str(run)}
    assert violated * 21 <= coverage["only"]["inside"] <= 6 * 21 == coverage["only"]["total"]


def test_domain_numbers_on_a_crowded_plot_never_cover_one_another():
    from matplotlib.figure import Figure

    from cegis.runtime.learning.plots import _number_domains

    ax = Figure().subplots()
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 1)
    wide = [np.array([[0, 0], [10, 0], [10, 0.5], [0, 0.5]])]
    strips = [
        np.array([[x, 0.6], [x + 0.1, 0.6], [x + 0.1, 1], [x, 1]]) for x in np.arange(0, 1, 0.1)
    ]
    shown = _number_domains(ax, wide + strips)
    centres = np.array([t.get_position() for t in ax.texts])
    assert shown == len(ax.texts) and 1 < shown < 11 and "1" in {t.get_text() for t in ax.texts}
    gaps = np.abs(centres[:, None] - centres[None])
    apart = (gaps[..., 0] >= 0.35) | (gaps[..., 1] >= 0.05)
    assert apart[~np.eye(shown, dtype=bool)].all()


def test_a_one_input_model_of_40_clusters_plots_with_every_legend_entry_inside(tmp_path):
    import warnings

    from learning_helpers import BRAKING

    from cegis.runtime.learning.plots import plot_model
    from cegis.runtime.surrogate.error_model import Box, Cluster, ErrorModel, Linear, OutputModel

    clusters = tuple(
        Cluster(Box((float(i),), (i + 0.8,)), Linear((0.0,), -0.1 * i), Linear((0.0,), 0.1 * i))
        for i in range(40)
    )
    model = ErrorModel({"d_hat": OutputModel("d_hat", ("d",), clusters)}, {"units": {"d": "m"}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # constrained layout warns when the legend crowds the axes
        paths = plot_model(model, BRAKING, tmp_path)
    assert [p.name for p in paths] == ["d_hat_model.png"]
