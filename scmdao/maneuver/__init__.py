"""The minimum-time maneuver optimal control problem (SPEC section 7)."""
