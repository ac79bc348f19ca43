"""Algorithm 1 end to end (`cegis check`): the loop, its run folder and its classification."""
