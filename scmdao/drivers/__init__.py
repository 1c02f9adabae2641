"""Drivers: the reference's random-restart strategy for disconnected feasible sets."""
