"""Parameter sweeps and Monte Carlo over many runs (``urblc sweep``)."""
