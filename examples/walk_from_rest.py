"""The paper's walk from rest, from Python: design the gait, build the
controller, simulate 20 steps from q_N = -10 deg, q_r = -20 deg and report.

Run: python examples/walk_from_rest.py
"""

import numpy as np

import discwalker as dw

robot = dw.load_robot("compass_disc")
gait = dw.design_gait(robot, dw.DesignSettings(step_angle=np.radians(12.0)))
ctrl = dw.PaperController(robot, gait, beta0=4.5, gamma=0.35)
loop = dw.ClosedLoop(robot, ctrl.blocks())

q0 = np.zeros(robot.n)
q0[robot.index("q_N")] = np.radians(-10.0)
q0[robot.index("q_r")] = np.radians(-20.0)
walk = loop.simulate(np.r_[q0, np.zeros(robot.n)], steps=20)

print(gait)
print(walk)
m = dw.walk_metrics(walk, robot, gait.period)
print(
    f"converged at step {m['converged_at']}, last period {m['final_period']:.4f} s "
    f"(nominal {gait.period:.4f} s), peak torques {np.round(m['peak_torque'], 2).tolist()} N m"
)
