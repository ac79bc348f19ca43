"""Metric Temporal Logic: formula objects and their robustness monitors."""
