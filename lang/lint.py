"""`cegis lint`: the diagnostics of files on disk, as text, JSON or SARIF 2.1.0."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable

from cegis.diagnostics import CegisError, Diagnostic, Severity
from cegis.files import FileError, NotText, read_text
from cegis.lang.analysis import analyze
from cegis.lang.codes import CODES
from cegis.lang.loader import not_utf8

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"


def lint_paths(paths: Iterable[str | os.PathLike[str]]) -> list[Diagnostic]:
    """Every finding in the given .scn/.mtl files, in order. A missing or unreadable file is a
    CegisError (a usage error), and so is one that is not a regular file or is too large; a
    file that is not UTF-8 text is an error at 1:1."""
    findings: list[Diagnostic] = []
    for path in paths:
        file = str(path)
        try:
            text = read_text(file)
        except NotText:
            findings.append(not_utf8(file))
            continue
        except FileError as error:
            raise CegisError(f"cegis lint: {error}") from None
        findings += analyze(text, file).diagnostics
    return findings


def to_text(diagnostics: list[Diagnostic]) -> str:
    return "".join(d.format() + "\n" for d in diagnostics)


def to_json(diagnostics: list[Diagnostic]) -> str:
    return json.dumps([d.to_json() for d in diagnostics], indent=2) + "\n"


def to_sarif(diagnostics: list[Diagnostic]) -> str:
    """A SARIF 2.1.0 log with one run of the tool `cegis lint`."""
    from cegis import __name__ as package

    used = sorted({d.code for d in diagnostics})
    rules = [{"id": code, "shortDescription": {"text": CODES.get(code, code)}} for code in used]
    level = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.INFO: "note"}
    results = []
    for d in diagnostics:
        message = d.message + (f" (hint: {d.hint})" if d.hint else "")
        results.append(
            {
                "ruleId": d.code,
                "ruleIndex": used.index(d.code),
                "level": level[d.severity],
                "message": {"text": message},
                "locations": [
                    {
                        "physicalLocation": {
                            "artifactLocation": {"uri": d.file.replace(os.sep, "/")},
                            "region": {
                                "startLine": d.line,
                                "startColumn": d.column,
                                "endLine": d.end_line,
                                "endColumn": d.end_column,
                            },
                        }
                    }
                ],
            }
        )
    log = {
        "$schema": SARIF_SCHEMA,
        "version": "2.1.0",
        "runs": [
            {
                "tool": {"driver": {"name": f"{package} lint", "rules": rules}},
                "columnKind": "unicodeCodePoints",
                "results": results,
            }
        ],
    }
    return json.dumps(log, indent=2) + "\n"
