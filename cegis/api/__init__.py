"""The Python API: falsify a Python model (falsification.py), ask/tell over any sampler
(sampling.py), spaces declared in Python (space.py), and the loop's steps (loop.py).

Everything here is re-exported, lazily, from the cegis package itself.
"""
