"""Bad contents inside a campaign store's traces (issue 23): each trace is checked when it is
read, and `cegis model fit` (or anything reading the store) says which sample is wrong in one
line, exit 2, instead of a traceback or a silent acceptance."""

import json
import sqlite3
import sys
from pathlib import Path

import pytest

from cegis.cli import main
from cegis.diagnostics import CegisError
from cegis.runtime.falsify.store import Store
from cegis.runtime.trace import MAX_MAGNITUDE, Trace

sys.path.insert(0, str(Path(__file__).parents[1] / "learning"))
from test_model_cli import run_dir  # noqa: E402, F401  (a fixture: 8 counterexample traces)


def corrupt(record: dict, how: str) -> dict:
    signals, perception = record["signals"], record["perception"]["d_hat"]
    if how == "perception shorter":
        perception["values"] = perception["values"][:-3]
    elif how == "huge value":
        perception["values"][4] = 1e308
    elif how == "signals a string":
        record["signals"] = "x"
    elif how == "a signal cut short":
        signals["theta"] = signals["theta"][:10]
    elif how == "negative dt":
        record["dt"] = -1
    elif how == "no signals":
        record["signals"] = {}
    elif how == "not JSON":
        return "{"
    return record


CASES = {
    "perception shorter": "perception d_hat values has 27 samples, the signals 30",
    "huge value": f"perception d_hat values holds 1e+308, beyond {MAX_MAGNITUDE:g}",
    "signals a string": "malformed (AttributeError: 'str' object has no attribute 'items')",
    "a signal cut short": "signal theta has 10 samples, the signals 30",
    "negative dt": "dt must be a positive number of seconds, not -1.0",
    "no signals": "it has no signals",
    "not JSON": "Expecting property name enclosed in double quotes",
}


@pytest.mark.parametrize("how", CASES)
def test_a_bad_trace_is_one_line_naming_its_sample(run_dir, tmp_path, capsys, how):  # noqa: F811
    store = run_dir / "store.sqlite"
    with sqlite3.connect(store) as db:
        (text,) = db.execute("SELECT trace FROM traces WHERE idx = 4").fetchone()
        bad = corrupt(json.loads(text), how)
        bad = bad if isinstance(bad, str) else json.dumps(bad)
        db.execute("UPDATE traces SET trace = ? WHERE idx = 4", (bad,))
    out = tmp_path / "model.json"
    assert main(["model", "fit", str(run_dir), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"{store}: sample 4: bad trace (")
    assert CASES[how] in err[0] and not out.exists()
    with Store(store) as opened, pytest.raises(CegisError, match="sample 4"):
        opened.trace(4)


def test_a_good_trace_reads_back_and_the_limit_is_inclusive(run_dir):  # noqa: F811
    with Store(run_dir / "store.sqlite") as store:
        trace = store.trace(4)
    trace.perception["d_hat"].values[0] = MAX_MAGNITUDE
    assert Trace.from_json(json.loads(json.dumps(trace.to_json()))).length == 30
