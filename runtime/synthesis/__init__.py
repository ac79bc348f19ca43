"""Robust controller synthesis on the surrogate model (docs/synthesis.md): `search.synthesize`."""
