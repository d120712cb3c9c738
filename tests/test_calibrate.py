"""The identification of b_psi from the paper's Section 4 numbers."""

from wingbeat.analysis.calibrate import calibrate_section4
from wingbeat.params import load_params

from tolerances import FORMULA


def test_fit_recovers_the_default_presets_damping():
    default = load_params()
    cal = calibrate_section4(load_params("mahjoubi2012-printed").model_copy(update={"wing": default.wing}))
    assert abs(cal.b_psi / default.wing.b_psi - 1) < 0.02
    assert abs(cal.J_psi / default.wing.J_psi - 1) < FORMULA  # held: exp(log(J_psi)), a few ulps (measured 7e-16)
    assert max(abs(r) for r in cal.residuals[:3]) < 0.03
