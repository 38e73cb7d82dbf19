"""Sweeps and Monte Carlo: specs, plans, batches, stores, reports; the batched scans."""
