"""The planning core: Steps 1-6 of the cycle (Sec. II-A). Imports neither physics nor plotting."""
