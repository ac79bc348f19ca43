"""`cegis prove`: sound interval reachability of the surrogate closed loop."""
