"""Generic compiled hybrid simulation (flow, guard, reset, monitor):
knows nothing of walkers."""
