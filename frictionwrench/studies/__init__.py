"""Studies built on the metrics: the friction continuation (and, from issue 4, the sweeps)."""
