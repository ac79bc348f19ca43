"""lang: .scn and .mtl text -> checked, compiled objects of cegis.runtime.

Nothing here imports pybullet or torch, and no user text is ever executed as Python.

    load(path)              a .scn file -> cegis.runtime.scenario.Scenario
    load_specs(path)        a .mtl file -> cegis.runtime.mtl.formula.SpecFile
    parse_formula(text)     one formula -> cegis.runtime.mtl.formula.Formula
    analyze(text, file)     diagnostics, symbols and references for lint and the editor
    lint_paths(paths)       the diagnostics of files on disk
    KEYWORDS                reserved words of each language ("scn", "mtl")
"""

from cegis.lang.analysis import analyze
from cegis.lang.keywords import KEYWORDS
from cegis.lang.lint import lint_paths
from cegis.lang.loader import load, load_specs, parse_formula

__all__ = ["KEYWORDS", "analyze", "lint_paths", "load", "load_specs", "parse_formula"]
