"""bench/case_studies.py: the tables of docs/case-studies.md match the records kept in
docs/records/, a stale table is found and rewritten, and a record is made from a run folder."""

import importlib.util
import json
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SPEC = importlib.util.spec_from_file_location("case_studies", ROOT / "bench" / "case_studies.py")
case_studies = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(case_studies)
RECORD = ROOT / "docs" / "records" / "lane" / "final-code" / "seed-2"


def test_the_docs_tables_match_their_records(capsys):
    assert case_studies.main([]) == 0, capsys.readouterr().out


def test_the_recorded_lane_run_is_the_row_the_doc_shows():
    result = json.loads((RECORD / "result.json").read_text())
    row = case_studies.row("final code", result)
    assert row.startswith("| final code | 2 | **success**, `no_counterexample` | 2 | 400 | 153 |")
    assert "| (-0.5, -0.8) -> (-3.23, -0.229) |" in row


def test_a_stale_table_is_reported_and_rewritten(tmp_path, capsys):
    doc = tmp_path / "doc.md"
    doc.write_text("before\n<!-- table lane/final-code -->\n| old |\n<!-- end table -->\nafter\n")
    assert case_studies.main(["--doc", str(doc)]) == 1
    assert "table lane/final-code differs" in capsys.readouterr().out
    assert case_studies.main(["--doc", str(doc), "--write"]) == 0
    text = doc.read_text()
    assert text.startswith("before\n") and text.endswith("<!-- end table -->\nafter\n")
    assert case_studies.table("lane/final-code") in text
    assert case_studies.main(["--doc", str(doc)]) == 0


def test_a_record_is_made_from_a_run_folder(tmp_path):
    run = tmp_path / "run"
    result = json.loads((RECORD / "result.json").read_text())
    for it in result["iterations"]:
        folder = run / f"iter-{it['iteration']:02d}"
        folder.mkdir(parents=True)
        shutil.copyfile(RECORD / f"{folder.name}.json", folder / "iteration.json")
    shutil.copyfile(RECORD / "result.json", run / "result.json")
    shutil.copyfile(RECORD / "model.json", run / result["model"])
    records = tmp_path / "records"
    argv = ["--records", str(records), "record", str(run), "--study", "lane"]
    assert case_studies.main([*argv, "--label", "Final code"]) == 0
    made = records / "lane" / "final-code" / "seed-2"
    kept = sorted(p.name for p in RECORD.iterdir())
    assert sorted(p.name for p in made.iterdir()) == kept
    for name in kept:
        if name != case_studies.META:
            assert (made / name).read_bytes() == (RECORD / name).read_bytes(), name
    assert json.loads((made / case_studies.META).read_text())["label"] == "Final code"
