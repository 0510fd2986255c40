"""Robustness to model errors: the plant's masses +10 %, inertias -10 %
while the controller keeps the nominal model; with and without the
step-to-step disc-speed regulation.

Run: python examples/model_error_robustness.py
"""

import numpy as np

import discwalker as dw

model = dw.load_robot("compass_disc")
plant = dw.apply_plant_error(model, "masses=+10%,inertias=-10%")
gait = dw.design_gait(model, dw.DesignSettings(step_angle=np.radians(12.0)))
x0 = np.r_[
    dw.nominal_velocity(model, gait, [gait.q_plus])[0][0],
    dw.nominal_velocity(model, gait, [gait.q_plus])[1][0],
]
for regulate in (False, True):
    ctrl = dw.PaperController(model, gait, regulate_disc=regulate)
    walk = dw.ClosedLoop(plant, ctrl.blocks()).simulate(x0, steps=30, record=False)
    m = dw.walk_metrics(walk, plant, gait.period)
    print(
        f"regulate_disc={regulate}: {walk.status.message}; last mean disc speed "
        f"{m['final_mean_disc_speed']:+.4f} rad/s, last period {m['final_period']:.4f} s"
    )
