"""Runs: simulate, logs (rerun, MCAP), output folders, interrupts, answers."""
