"""Steady level and turning trim (SPEC section 6)."""
