"""Stability of the paper's orbit: the Poincare return map's eigenvalues,
numerically (Newton + finite differences) and from the paper's closed-form
linearization (corrected, and as printed).

Run: python examples/poincare_eigenvalues.py
"""

import numpy as np

import discwalker as dw

robot = dw.load_robot("compass_disc")
gait = dw.design_gait(robot, dw.DesignSettings(step_angle=np.radians(12.0)))
ctrl = dw.PaperController(robot, gait)

cycle = dw.controlled_cycle(robot, ctrl)
closed = dw.closed_form_jacobian(robot, ctrl)
print(cycle)
print("numeric     :", np.round(cycle.eigenvalues, 6))
print("closed form :", np.round(closed.eigenvalues(), 6))
print("as printed  :", np.round(closed.eigenvalues(printed=True), 6))
