"""Return maps of every controller in the full-state chart, and the HZD
baseline's zero dynamics (restricted Poincare map) against them.

References: the paper's closed-form linearization (its own chart, checked in
``test_closed_form.py``), scipy's integration of the zero dynamics' ODE, the
gait's momentum reference ``S`` (the designed orbit), and closed-loop
simulations at increasing gains.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment

from conftest import designed, discwalker_cli, robot
from discwalker.analysis import zero_dynamics as ZD
from discwalker.analysis.closed_form import closed_form_jacobian
from discwalker.analysis.fixed_points import newton
from discwalker.analysis.poincare import (
    FullStateChart,
    full_state_cycle,
    full_state_map,
    nominal_pre_impact,
    poincare_report,
)
from discwalker.closedloop.loop import Checks, ClosedLoop
from discwalker.control.controllers import HZDController, PaperController, TimeController
from discwalker.control.plant_errors import apply_plant_error
from discwalker.gait.design import nominal_velocity

ERROR = "masses=+10%,inertias=-10%"  # the claims table's model error


@functools.cache
def gait():
    return designed("compass_disc", 12)


def hzd(k: float = 1.0) -> HZDController:
    """HZD with its output poles (-10, -30 1/s at k = 1) scaled by ``k``."""
    r = robot("compass_disc")
    return HZDController(r, gait(), kp=300 * k * k, kv=40 * k, kp_disc=300 * k * k, kv_disc=40 * k)


def paired(a, b):
    """Largest distance between two spectra paired one to one (optimal pairing)."""
    cost = np.abs(np.subtract.outer(np.asarray(a), np.asarray(b)))
    i, j = linear_sum_assignment(cost)
    return cost[i, j].max()


def test_paper_full_state_spectrum_is_the_closed_form_one_plus_the_cyclic_disc():
    r = robot("compass_disc")
    c = PaperController(r, gait())
    fs = full_state_cycle(r, c)
    assert fs.chart.names() == ["q_r", "dq_d", "dq_r", "dq_N"]
    assert fs.fixed.jacobian.rel_change < 1e-6  # the difference step has converged
    cf = closed_form_jacobian(r, c).eigenvalues()
    assert paired(fs.eigenvalues, cf) < 1e-6
    # keeping the cyclic disc angle adds exactly the neutral eigenvalue 1
    loop = ClosedLoop(r, c.blocks(), checks=Checks(friction=False, normal=False))
    chart = FullStateChart(r, disc_angle=True)
    fz = newton(full_state_map(loop, chart), chart.z_from_x(nominal_pre_impact(c)), h=1e-5)
    assert paired(fz.eigenvalues, np.r_[cf, 1.0]) < 1e-6


def test_disc_regulation_adds_its_offset_to_the_chart_and_stays_stable():
    r = robot("compass_disc")
    fs = full_state_cycle(r, PaperController(r, gait(), regulate_disc=True))
    assert fs.chart.names()[-1] == "sigma_offset" and fs.chart.size == 5
    # on the model the regulated orbit is the designed one, offset 0
    assert abs(fs.fixed.z[-1]) < 1e-9
    plain = closed_form_jacobian(r, PaperController(r, gait())).eigenvalues()
    assert fs.spectral_radius < 1
    # the offset's memory couples to the walk: the spectrum is not the plain one plus a mode
    assert min(paired(fs.eigenvalues, np.r_[plain, x]) for x in (0.0, 0.5, 1.0)) > 1e-2


def test_time_controller_has_a_neutral_disc_speed_mode():
    r = robot("compass_disc")
    rep = poincare_report(r, TimeController(r, gait()))
    ev = rep["eigenvalues_full_state"]
    assert abs(ev[0] - 1) < 1e-5 and np.all(np.abs(ev[1:]) < 0.01)
    vec = rep["full_state"]["dominant_mode"]["eigenvector"]
    assert abs(abs(vec["dq_d"]) - 1) < 1e-6
    assert all(abs(v) < 1e-4 for k, v in vec.items() if k != "dq_d")


def test_zero_dynamics_fixed_point_is_the_designed_orbit_and_slope_the_full_state_eigenvalue():
    r = robot("compass_disc")
    g = gait()
    zd = ZD.zero_dynamics_map(r, g)
    # the designed orbit lies on the zero dynamics: sigma^- = S(q_N^-), sigma^+ = S(q_N^+)
    assert zd.sigma_minus_star == pytest.approx(g.S(g.q_minus)[0][0], rel=1e-7)
    assert zd.delta == pytest.approx(g.S(g.q_plus)[0][0] / g.S(g.q_minus)[0][0], rel=1e-9)
    assert zd(zd.zeta_star) == pytest.approx(zd.zeta_star, rel=1e-12) and zd.walks
    fs = full_state_cycle(r, hzd())
    assert fs.chart.names()[0] == "q_d"  # HZD reads the disc angle
    assert fs.fixed.jacobian.rel_change < 1e-6
    # Z is invariant on the model: delta_zero^2 is in the full spectrum at any gain
    assert abs(fs.eigenvalues[0] - zd.delta2) < 1e-6
    assert np.all(np.abs(fs.eigenvalues[1:]) < 0.01)


def test_zero_dynamics_closed_form_against_integrating_its_ode():
    """zeta^- = zeta^+ - V_zero(theta^-) against scipy on dtheta/dt = sigma / I,
    dsigma/dt = k_2 (the plant with the model error: any robot will do)."""
    r = apply_plant_error(robot("compass_disc"), ERROR)
    g = gait()
    zd = ZD.zero_dynamics_map(r, g)

    def f(t, x):
        q, tan = ZD._on_z(g, x[0])
        inertia, k2 = ZD._inertia_k2(r, q, tan)
        return [x[1] / inertia[0], k2[0]]

    done = lambda t, x: x[0] - g.q_minus  # noqa: E731
    done.terminal = True
    sigma_plus = 2.4
    sol = solve_ivp(f, (0, 5), [g.q_plus, sigma_plus], events=done, rtol=1e-11, atol=1e-12)
    zeta_minus = 0.5 * sol.y_events[0][0][1] ** 2
    assert zeta_minus == pytest.approx(0.5 * sigma_plus**2 - zd.V_minus, rel=1e-6)


def test_high_gain_limit_of_the_full_map_is_the_plants_zero_dynamics():
    """Under a model error Z is not impact invariant; as the gains grow the
    dominant full-state eigenvalue tends to the plant's delta_zero^2."""
    r = robot("compass_disc")
    plant = apply_plant_error(r, "masses=+3%,inertias=-3%")
    slope = ZD.zero_dynamics_map(plant, gait()).delta2
    gaps = [abs(full_state_cycle(plant, hzd(k)).eigenvalues[0] - slope) for k in (1, 2, 4)]
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 2e-4 < gaps[0]


def test_model_error_leaves_hzd_no_walking_orbit_and_the_zero_dynamics_says_when_it_falls():
    r = robot("compass_disc")
    g = gait()
    plant = apply_plant_error(r, ERROR)
    zd = ZD.zero_dynamics_map(plant, g)
    # a fixed point exists, but below the midstance barrier: q_N would stop
    assert np.isfinite(zd.zeta_star) and not zd.walks and zd.margin < 0
    Q, DQ = nominal_velocity(r, g, [g.q_plus])  # the claims' start on the orbit
    q0, dq0 = Q[0], DQ[0]
    predicted = zd.walk(float(plant.mass_matrix(q0)[-1] @ dq0))
    loop = ClosedLoop(plant, hzd(4).blocks(), checks=Checks(friction=False, normal=False))
    tr = loop.simulate(np.r_[q0, dq0], steps=30, record=False)
    assert "falls backwards" in tr.status.message
    assert len(tr.steps) == predicted
    rep = poincare_report(plant, hzd())
    assert rep["fixed_point"] is None and "no periodic orbit" in rep["failure"]
    assert rep["zero_dynamics_model"]["walks"] and not rep["zero_dynamics"]["walks"]


def _cli(*args):
    return discwalker_cli(*args)


def test_poincare_command_takes_every_controller():
    import json

    res = _cli("poincare", "--controller", "hzd", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["full_state"]["coordinates"] == ["q_d", "q_r", "dq_d", "dq_r", "dq_N"]
    ev = np.array(d["eigenvalues_full_state"])  # [re, im] pairs, as for the paper's
    assert ev.shape == (5, 2) and abs(ev[0, 0] - d["zero_dynamics"]["slope"]) < 1e-6
    res = _cli("poincare", "--controller", "time")
    assert res.returncode == 0, res.stderr
    assert "neutral" in res.stdout and "dq_d" in res.stdout
    res = _cli("poincare", "--controller", "hzd", "--plant-error", ERROR)
    assert res.returncode == 1 and "no periodic orbit" in res.stdout
    assert "q_N stops within a step" in res.stdout


def test_zero_dynamics_bound_out_of_range_is_one_line_exit_2():
    res = _cli("design", "--zd-slope-max", "1.5")
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and "between 0 and 1" in res.stderr


def test_the_gait_for_hzd_meets_its_zero_dynamics_bound():
    from discwalker.app.claims import HZD_SLOPE_MAX, hzd_gait
    from discwalker.app.experiment import Experiment

    r = robot("compass_disc")
    hg = hzd_gait(Experiment.from_values({}), r)
    assert hg.settings["zd_slope_max"] == HZD_SLOPE_MAX
    zd = ZD.zero_dynamics_map(r, hg)
    assert zd.delta2 <= HZD_SLOPE_MAX + 1e-6 and zd.walks
    assert zd.delta2 < ZD.zero_dynamics_map(r, gait()).delta2
    # the bound constrains the closed loop: HZD's full map contracts at that rate
    assert abs(full_state_cycle(r, HZDController(r, hg)).eigenvalues[0] - zd.delta2) < 1e-6
