"""Hovering through a side gust with body-relative blade elements and imperfect sensors, and the
passive damping the flapping wings give once they see the body's motion (issue 11)."""

import numpy as np

import wingbeat

params = wingbeat.load_params(overrides={"aero.body_relative": True})
flight = wingbeat.fly(params, "perturbation", duration_s=3.0, impulse_force_N=(0, 0, 0), impulse_torque_Nm=(0, 0, 0),
                      gust_m_s=(0.0, 0.5, 0.0), gust_start_s=1.0, gust_length_s=0.5,  # 0.5 m/s, from the right
                      latency_s=0.02, bias_pos_mm=(0.0, 0.0, 1.0))                    # sensors 20 ms late, 1 mm high
drift = np.abs(flight.dataset.position.sel(axis="y")).max().item()
wind = np.linalg.norm(flight.dataset.wind, axis=-1).max()
print(f"largest sideways drift {drift * 100:.1f} cm in a gust of {wind:.2f} m/s")

d = wingbeat.damping(params)  # the same vehicle, held level at hover, moving a little
print(f"flapping counter-force dF_x/du = {d.force_velocity[0, 0]:.4f} N s/m, "
      f"counter-torque dM_z/dr = {d.moment_rate[2, 2]:.2e} N m s")
