"""lang: .scn and .mtl text -> checked, compiled objects of cegis.runtime.

Nothing here imports pybullet or torch, and no user text is ever executed as Python.
"""
