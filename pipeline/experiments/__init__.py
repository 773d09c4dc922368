"""Experiments that reproduce the paper's results."""
