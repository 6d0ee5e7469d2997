"""Outputs of a run: the CSV writer and the plots (later sinks go here too)."""
