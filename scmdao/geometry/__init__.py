"""Vehicle design description, geometry and mass properties (SPEC section 1)."""
