"""Baselines built on the public API only; each script exposes ``run(**kwargs)``."""
