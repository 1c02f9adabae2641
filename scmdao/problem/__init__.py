"""Case files, the assembled OpenMDAO problem and the studies (SPEC sections 8, 9)."""
