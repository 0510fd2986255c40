"""Gait design: impact-invariant references h_r_ref, V and S (paper sec. 3)
and the frozen :class:`~discwalker.gait.gait.Gait`; :mod:`.design` is the
entry point, :mod:`.orbit` the one evaluator of the nominal orbit (the
modules are listed in :mod:`discwalker.gait.design`)."""
