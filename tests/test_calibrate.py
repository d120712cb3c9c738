"""The identification of b_psi from the paper's Section 4 numbers."""

import math

from wingbeat.analysis.calibrate import CONDITIONS, K_STAR, TARGETS, calibrate_section4
from wingbeat.analysis.forcemap import point_forces
from wingbeat.params import load_params, with_overrides

from tolerances import FORMULA


def test_fit_recovers_the_default_presets_damping():
    default = load_params()
    cal = calibrate_section4(load_params("mahjoubi2012-printed").model_copy(update={"wing": default.wing}))
    assert abs(cal.b_psi / default.wing.b_psi - 1) < 0.02
    assert abs(cal.J_psi / default.wing.J_psi - 1) < FORMULA  # held: exp(log(J_psi)), a few ulps (measured 7e-16)
    assert max(abs(r) for r in cal.residuals[:3]) < 0.03
    # the misfits are those of the fitted wing's own cycle averages (the force map's program, not the fit's):
    fitted = with_overrides(default, wing={"b_psi": cal.b_psi})
    at0, at15 = point_forces(fitted, K_STAR, 0.0), point_forces(fitted, K_STAR, -15.0)
    lift0 = at0["mean_lift_per_weight"]
    # the fourth, dL/dlog k at k* relative to L there, by central differences in log k
    up, down = (point_forces(fitted, K_STAR * math.exp(s), 0.0)["mean_lift_per_weight"] for s in (1e-3, -1e-3))
    expected = (lift0 / TARGETS["lift_0"] - 1, at15["mean_lift_per_weight"] / TARGETS["lift_15"] - 1,
                at15["mean_thrust_per_weight"] / TARGETS["thrust_15"] - 1, (up - down) / 2e-3 / lift0)
    for name, got, want in zip(CONDITIONS, cal.residuals, expected):
        assert abs(got - want) < 2e-4, (name, got, want)  # other RK4 step counts: measured within 1e-5
