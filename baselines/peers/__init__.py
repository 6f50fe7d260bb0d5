"""Adapters for public peers (optional extras), run through the same evaluation."""
