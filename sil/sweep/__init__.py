"""Campaigns (issue 21): parameter sweeps and Monte-Carlo runs of an experiment kind, in
process or through the SIL, on a local process pool or Dask (python -m sil sweep; cli.py)."""
