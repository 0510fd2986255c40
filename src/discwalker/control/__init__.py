"""Controllers: the paper's two-level law and the baselines (HZD,
time-indexed), their compiled laws, and plant-parameter errors."""
