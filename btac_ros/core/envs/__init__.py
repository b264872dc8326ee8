"""Gymnasium environments of the core."""
