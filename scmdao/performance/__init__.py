"""Mission performance: Breguet range (SPEC section 8)."""
