"""The stroke-averaged vehicle under a Section 7.5 blow: the impulse's force and torque, each where it belongs."""

import numpy as np

from wingbeat.analysis import averaged as av
from wingbeat.api import flight_setup
from wingbeat.sim.trim import hover_command
from wingbeat.sim.scenario_config import make_scenario

from hold import Hold


def test_a_blow_changes_momentum_by_its_force_and_spin_by_its_torque(params):
    """Trimmed and held at the trim, the vehicle gets a blow of force F alone, or of torque T alone, for
    20 ms.  After it: the force leaves the momentum m v = F dt (to 2 %: the quadratic drag takes 0.5 %)
    and no rotation; the torque leaves the angular impulse balance of Eq 33, J omega + b_omega angles =
    T dt (small angles: the angles are the integral of omega; to 1e-3, measured 1e-4), and no velocity."""
    s = flight_setup(params)
    hold = Hold(hover_command(s))
    b = params.body
    force, torque, dt = np.array([0.011, -0.017, 0.013]), np.array([2.1e-5, -1.3e-5, 1.7e-5]), 0.02
    blows = [make_scenario(name="perturbation", duration_s=0.1, event_time_s=0.03, impulse_duration_s=dt,
                           impulse_force_N=tuple(f), impulse_torque_Nm=tuple(t))
             for f, t in ((force, (0.0,) * 3), ((0.0,) * 3, torque))]
    rec = av.fly_averaged(params, blows, hold)
    pushed, spun = rec.at(0), rec.at(1)
    after = 6  # the tick after the blow (ticks 3 and 4 of 10 ms)
    np.testing.assert_allclose(b.m_body * pushed.velocity[after], force * dt, rtol=0.02)
    assert np.abs(pushed.rates[after]).max() < 1e-9
    J = np.array([b.J_xx, b.J_yy, b.J_zz])
    np.testing.assert_allclose(J * spun.rates[after] + b.b_omega * spun.angles[after], torque * dt, rtol=1e-3)
    assert np.abs(spun.rates[after]).min() > 1e-3 and np.abs(spun.velocity[after]).max() < 1e-3 * 0.05
    assert np.abs(pushed.velocity[2]).max() < 1e-9 and np.abs(spun.rates[2]).max() < 1e-9  # nothing before it
