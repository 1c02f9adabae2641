"""The minimum-time maneuver optimal control problem (SPEC section 7)."""

#: Default number of grid intervals of the transcription: the smallest round number at which
#: doubling the grid moves the nominal T_mocp by under 1 % (60 -> 120: -0.89 %; 40 -> 80 was
#: -1.32 %; docs/model.md 12.6). Here, without imports, so that the command line reads it cheaply.
DEFAULT_INTERVALS = 60
