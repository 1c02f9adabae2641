"""Six-degree-of-freedom flight mechanics (SPEC section 2)."""
