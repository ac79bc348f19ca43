"""The reserved words of .scn and .mtl, read from the grammars (editor completion, TextMate)."""

from cegis.lang.syntax import keywords

KEYWORDS: dict[str, tuple[str, ...]] = {"scn": keywords("scn"), "mtl": keywords("mtl")}
