"""Runnable examples of the navctl package (python -m navctl.examples.NAME)."""
