"""Baselines: the correlative scan matcher, the 1D panoramic network, peers."""
