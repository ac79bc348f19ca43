"""Metric Temporal Logic: formula objects and their robustness monitors.

formula         the Formula dataclasses lang/ compiles .mtl specs to (shared contract)
monitor         exact robustness on numpy arrays: robustness, evaluate_specs
torch_monitor   differentiable robustness on [batch, time] tensors, exact or smooth
explain         the predicate and sample that set a robustness value; first violation
semantics       the semantics, written once over an Algebra (numpy_algebra, torch_monitor)
samples         time bounds in seconds -> sample offsets
csvtrace        CSV traces for `cegis monitor`
"""
