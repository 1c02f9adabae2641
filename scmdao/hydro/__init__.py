"""Hydrodynamic loads: cavitator, fins and afterbody planing (SPEC sections 3 to 5)."""
