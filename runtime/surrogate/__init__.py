"""The surrogate model M: its learned perception error model and the one surrogate rollout."""
