"""The minimum-time maneuver optimal control problem (SPEC section 7)."""

#: Default number of grid intervals of the transcription. Doubling it to 80 moves the nominal
#: T_mocp by -1.32 %, over the 1 % criterion; 60 intervals meet it (60 -> 120: -0.89 %) but the
#: A2 optimum then needs 1297 IPOPT iterations from a cold start, past the 300 of a cold start,
#: so 40 stays the default until fine grids converge as fast (docs/solver_notes.md 12.6). Here,
#: without imports, so that the command line reads it cheaply.
DEFAULT_INTERVALS = 40
