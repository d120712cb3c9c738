"""One wing's forces: cycle averages, a batch over set points, and their derivatives (Section 4)."""

import jax
import jax.numpy as jnp

import wingbeat

params = wingbeat.load_params()  # the default preset, mahjoubi2012
weight = params.weight           # m_body g [N]: the paper's force unit

# the periodic stroke cycle at the paper's lift-optimal stiffness, psi_0 = 0 and -15 deg
for psi0_deg in (0.0, -15.0):
    avg = wingbeat.cycle_average(params, 1.4e-3, psi0_deg)
    print(f"psi_0 = {psi0_deg:+5.1f} deg: lift {float(avg.lift) / weight:.4f}, thrust {float(avg.thrust) / weight:+.4f} "
          "body weights per wing")

# a batch: thrust over set points, one vmap call
psi0s = jnp.linspace(-30.0, 30.0, 7)
thrust = jax.vmap(lambda p: wingbeat.cycle_average(params, 1.4e-3, p).thrust)(psi0s)
print("thrust / weight over psi_0 =", [round(float(p), 1) for p in psi0s], "deg:", [round(float(t) / weight, 3) for t in thrust])

# derivatives, reverse mode: d(lift)/d(k_rot) and d(lift)/d(J_psi) by implicit differentiation
lift = lambda k, J: wingbeat.cycle_average(params, k, -15.0, {"wing.J_psi": J}).lift  # noqa: E731
dk, dJ = jax.grad(lift, argnums=(0, 1))(1.4e-3, params.wing.J_psi)
print(f"d lift / d k_rot = {float(dk):.4g} N per N m/rad, d lift / d J_psi = {float(dJ):.4g} N per kg m^2")
