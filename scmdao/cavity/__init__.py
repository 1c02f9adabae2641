"""Cavitation number, cavitator drag, cavity shape and cavity memory (SPEC section 3)."""
