"""Numerical building blocks shared by every discipline."""
