"""The case studies' tables, regenerated from the records kept in the repository.

    python bench/case_studies.py                 # check: exit 1 if a table in the doc differs
    python bench/case_studies.py --write         # rewrite the tables from the records
    python bench/case_studies.py record RUN_DIR --study lane --label "final code"

A record is what a reader needs to check a reported `cegis check` run, without its stores or
traces: docs/records/<study>/<label>/seed-<S>/ holds the run's result.json, its per-iteration
summaries (iter-NN.json, each a copy of RUN_DIR/iter-NN/iteration.json) and its final model
(model.json), where <label> is the label made into a name ("final code" -> final-code).

docs/case-studies.md marks each table made from records with comments:

    <!-- table lane/final-code -->
    | run | seed | ... |
    <!-- end table -->

and the table is one row per seed of docs/records/lane/final-code/, in seed order. Tables of
runs made before records were kept are plain Markdown, outside any marker.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "case-studies.md"
RECORDS = ROOT / "docs" / "records"
META = "record.json"
HEADER = (
    "| run | seed | result | iterations | simulations | counterexample traces | controllers "
    "| wall |\n|---|---|---|---|---|---|---|---|"
)
TABLE = re.compile(r"<!-- table (\S+) -->\n(.*?)<!-- end table -->", re.S)


def slug(label: str) -> str:
    """The folder name of a label: lower case, runs of other characters as one dash."""
    name = re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")
    if not name:
        raise SystemExit(f"--label {label!r} has no letter or digit to name a folder by")
    return name


def record(run: Path, study: str, label: str, records: Path = RECORDS) -> Path:
    """Copy the compact record of the check run in `run`; returns its folder."""
    result_path = run / "result.json"
    if not result_path.is_file():
        raise SystemExit(f"{run}: no result.json (not a finished cegis check run)")
    result = json.loads(result_path.read_text(encoding="utf-8"))
    if not re.fullmatch(r"[a-z0-9][a-z0-9-]*", study):
        raise SystemExit(f"--study {study!r}: use lower-case letters, digits and dashes")
    folder = records / study / slug(label) / f"seed-{result['seed']}"
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    shutil.copyfile(result_path, folder / "result.json")
    for it in result["iterations"]:
        k = it["iteration"]
        shutil.copyfile(run / f"iter-{k:02d}" / "iteration.json", folder / f"iter-{k:02d}.json")
    if result.get("model"):
        shutil.copyfile(run / result["model"], folder / "model.json")
    meta = {"study": study, "label": label, "seed": result["seed"], "run": str(run)}
    (folder / META).write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return folder


def table(name: str, records: Path = RECORDS) -> str:
    """The Markdown table of the records of `name` ("<study>/<label>"), one row per seed."""
    folders = sorted(
        (records / name).glob("seed-*"), key=lambda f: int(f.name.removeprefix("seed-"))
    )
    if not folders:
        raise SystemExit(f"{DOC.name}: table {name} has no records in {records / name}")
    rows = [HEADER]
    for folder in folders:
        meta = json.loads((folder / META).read_text(encoding="utf-8"))
        result = json.loads((folder / "result.json").read_text(encoding="utf-8"))
        rows.append(row(meta["label"], result))
    return "\n".join(rows) + "\n"


def row(label: str, result: dict[str, Any]) -> str:
    """One run: its result, counts, the controllers it went through and its wall time."""
    cells = [
        label,
        str(result["seed"]),
        verdict(result),
        str(len(result["iterations"])),
        str(result["simulations"]),
        str(result["counterexamples"]),
        " -> ".join(step(it) for it in result["iterations"]),
        wall(result["time_s"]),
    ]
    return "| " + " | ".join(cells) + " |"


def verdict(result: dict[str, Any]) -> str:
    status, reason = result["status"], result["reason"]
    if status == "success":
        return f"**success**, `{reason}`"
    return f"{'no verdict' if status == 'inconclusive' else status}, `{reason}`"


def step(it: dict[str, Any]) -> str:
    """An iteration's controller, or `none (best ...: spec value)` when synthesis failed."""
    synthesis = it["synthesis"]
    shown = ", ".join(f"{v:.3g}" for v in it["controller"].values())
    if synthesis["status"] == "success":
        return f"({shown})"
    specs = synthesis["robustness"]["specs"]
    weakest = min(specs, key=lambda name: float(specs[name]))
    value = float(specs[weakest])
    margin = float(synthesis["objective"].get("margin", 0.0))
    why = ""
    if value >= margin:  # feasible on what it knew; the soundness check's last finding stands
        why = ", a violation the soundness check found when the budget ended"
    elif value >= 0:
        why = " < margin"
    return f"none (best {shown}: {weakest} {value:+.2g}{why})"


def wall(seconds: float) -> str:
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest} s" if minutes else f"{rest} s"


def regenerate(doc: Path = DOC, records: Path = RECORDS, write: bool = False) -> int:
    """Check (or with `write`, rewrite) every marked table of `doc`; the exit status."""
    text = doc.read_text(encoding="utf-8")
    if not TABLE.search(text):
        print(f"{doc}: no <!-- table ... --> marker", file=sys.stderr)
        return 1
    stale = [m.group(1) for m in TABLE.finditer(text) if m.group(2) != table(m.group(1), records)]
    if write:
        new = TABLE.sub(
            lambda m: (
                f"<!-- table {m.group(1)} -->\n{table(m.group(1), records)}<!-- end table -->"
            ),
            text,
        )
        doc.write_text(new, encoding="utf-8")
        print(f"wrote {doc}: {len(stale)} of {len(TABLE.findall(text))} tables changed")
        return 0
    for name in stale:
        print(f"{doc}: table {name} differs from its records (--write rewrites it)")
    return 1 if stale else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the tables")
    parser.add_argument("--doc", type=Path, default=DOC, help=argparse.SUPPRESS)
    parser.add_argument("--records", type=Path, default=RECORDS, help=argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command")
    make = sub.add_parser("record", help="keep the compact record of a check run")
    make.add_argument("run", type=Path, metavar="RUN_DIR")
    make.add_argument("--study", required=True, help="the case study: lane, braking")
    make.add_argument("--label", required=True, help='the run column of its table: "final code"')
    args = parser.parse_args(argv)
    if args.command == "record":
        folder = record(args.run, args.study, args.label, args.records)
        print(f"wrote {folder}; table {args.study}/{slug(args.label)}")
        return 0
    return regenerate(args.doc, args.records, args.write)


if __name__ == "__main__":
    sys.exit(main())
