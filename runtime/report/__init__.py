"""The report of a check run: plots and one self-contained HTML page."""
