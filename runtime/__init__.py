"""runtime: runs what lang compiled (monitors, simulators, falsification, learning, synthesis)."""
