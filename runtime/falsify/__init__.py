"""Falsification campaigns: the verifier of Algorithm 1.

- samplers/  one propose/observe interface and its registry (random, halton, sobol, corners,
             cross-entropy, annealing, bayesian); search.py runs one per spec, in turns;
- problem.py the seam a campaign searches (a space, specs, params -> robustness and trace) and
             the worker function; problems.py: a scenario's closed loop, benchmark functions;
- executors.py local process pool, Dask, or this process (inline), all concurrent.futures
             executors;
- campaign.py batches, retries, timeouts, resume; store.py the SQLite store (its reader API,
             `Store(path).samples()` / `.counterexamples()`, serves the learning step);
- analysis.py violation rate, decision-tree rules, CSV; progress.py the progress display.
"""
