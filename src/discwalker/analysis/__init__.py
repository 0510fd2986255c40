"""Plain-numpy analysis of robots, gaits and controllers: passive and
controlled Poincare maps, the closed-form linearization, gain studies, metrics.

Pure functions of library objects (no experiment files, no options)."""
