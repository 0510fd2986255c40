"""Gait design: impact-invariant references h_r_ref, V and S (paper sec. 3)
and the frozen :class:`~discwalker.gait.gait.Gait`."""
