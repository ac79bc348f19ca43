"""The same seed gives the same points through the API's ask/tell as through `cegis falsify`."""

from pathlib import Path

import cegis
from cegis.cli import main
from cegis.runtime.falsify.store import Store

ROOT = Path(__file__).resolve().parents[2]


def test_ask_tell_proposes_what_cegis_falsify_ran(tmp_path):
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{ROOT / "specs" / "lane.mtl"}"')
    scn = tmp_path / "lane_short.scn"
    scn.write_text(text.replace("terminate after 4 s", "terminate after 0.5 s"))
    out = tmp_path / "run"
    args = ["falsify", str(scn), "--sampler", "bayesian", "--budget", "14", "--batch", "4"]
    args += ["--seed", "3", "--workers", "1", "--camera", "32x24", "--out", str(out)]
    assert main(args) in (0, 1)
    with Store(out / "store.sqlite") as store:
        ran = store.samples()

    # bayesian starts with 10 design points: the last batches are the GP's, fed by the told values
    search = cegis.sampler("bayesian", scn, seed=3, specs=("bounded", "settles"))
    space = search.space
    for start in range(0, 14, 4):
        batch = ran[start : start + 4]
        asked = search.ask_dicts(len(batch))
        assert asked == [{p.name: p.in_unit(s.params[p.name]) for p in space.params} for s in batch]
        search.tell(asked, [s.robustness if s.status == "ok" else None for s in batch])
