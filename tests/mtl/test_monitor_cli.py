"""`cegis monitor SPECS.mtl TRACE.csv`: verdicts, explanations, exit codes, CSV errors."""

from pathlib import Path

import numpy as np
import pytest

from cegis.cli import main
from cegis.lang import load_specs
from cegis.runtime.mtl.monitor import robustness

LANE = str(Path(__file__).resolve().parents[2] / "specs" / "lane.mtl")


def write(tmp_path: Path, text: str, name: str = "trace.csv") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def lane_csv(tmp_path: Path, d: np.ndarray, theta: np.ndarray, dt: float = 0.05) -> str:
    rows = [
        f"{k * dt:.4f},{float(a)!r},{float(b)!r}"
        for k, (a, b) in enumerate(zip(d, theta, strict=True))
    ]
    return write(tmp_path, "time,d,theta\n" + "\n".join(rows) + "\n")


T = np.arange(100) * 0.05
SETTLING = {"d": 0.6 * np.exp(-T) * np.cos(3 * T), "theta": 0.2 * np.exp(-T)}


def test_satisfied_specs_exit_0_and_print_their_robustness(tmp_path, capsys):
    assert main(["monitor", LANE, lane_csv(tmp_path, **SETTLING)]) == 0
    out = capsys.readouterr().out
    for spec in load_specs(LANE).specs:
        value = robustness(spec.formula, SETTLING, 0.05)[0]
        assert f"{value:.6g}" in out and spec.name in out
    assert "VIOLATED" not in out


def test_violated_spec_exits_1_with_when_and_why(tmp_path, capsys):
    d = SETTLING["d"].copy()
    d[40:] = 0.5  # never settles within 0.3 m
    assert main(["monitor", LANE, lane_csv(tmp_path, d, SETTLING["theta"])]) == 1
    lines = capsys.readouterr().out.splitlines()
    row = next(i for i, line in enumerate(lines) if line.startswith("settles"))
    assert "-0.2" in lines[row] and "VIOLATED" in lines[row]
    assert "first violated at t = 4 s" in lines[row + 1]  # the deadline of eventually[0, 4 s]
    assert "set by abs(d) <= 0.3 at t = 2 s" in lines[row + 2]


def test_spec_filter_and_dt_override(tmp_path, capsys):
    path = lane_csv(tmp_path, **SETTLING)
    assert main(["monitor", LANE, path, "--spec", "bounded", "--dt", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "bounded" in out and "settles" not in out
    assert main(["monitor", LANE, path, "--spec", "nope"]) == 2
    assert "no spec named 'nope'" in capsys.readouterr().err


def test_trace_without_time_column_needs_dt(tmp_path, capsys):
    path = write(tmp_path, "d,theta\n0.1,0\n0.2,0\n")
    assert main(["monitor", LANE, path]) == 2
    assert "--dt" in capsys.readouterr().err
    assert main(["monitor", LANE, path, "--dt", "0.05"]) == 0


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ("time,d\n0,0.1\n0.05,0.2\n", ":1:1:", "no column for signal 'theta'"),
        ("time,d,theta\n0,0.1,0\n0.05,0.2\n", ":3:1:", "2 fields, but the header has 3"),
        ("time,d,theta\n0,0.1,0\n0.05,abc,0\n", ":3:6:", "'abc' is not a number (column 'd')"),
        ("time,d,theta\n0,0.1,0\n0.05,nan,0\n", ":3:6:", "NaN in column 'd'"),
        ("time,d,theta\n0,0,0\n0.05,0,0\n0.15,0,0\n0.2,0,0\n", ":4:1:", "uniform"),
        ("time,d,theta\n", ":1:1:", "no data rows"),
        ("", ":1:1:", "empty file"),
    ],
)
def test_bad_csv_is_one_line_with_its_location(tmp_path, capsys, text, where, message):
    path = write(tmp_path, text)
    assert main(["monitor", LANE, path]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(path + where) and message in err[0]


def test_missing_files_are_errors_not_tracebacks(tmp_path, capsys):
    assert main(["monitor", LANE, str(tmp_path / "none.csv")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert main(["monitor", str(tmp_path / "none.mtl"), lane_csv(tmp_path, **SETTLING)]) == 2


def test_a_bound_of_1e308_seconds_is_monitored_not_an_overflow(tmp_path, capsys):
    specs = tmp_path / "big.mtl"
    specs.write_text("signal d : m\nspec a = always[0, 1e308 s] (abs(d) <= 1 m)\n")
    trace = tmp_path / "t.csv"
    trace.write_text("time,d\n0,0.1\n0.05,1.5\n")
    assert main(["monitor", str(specs), str(trace)]) == 1
    assert "-0.5" in capsys.readouterr().out
