"""Figures (matplotlib, imported lazily): one module per study."""
