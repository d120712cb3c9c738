"""The aerodynamics' model form: the paper's delayed-stall coefficients or Dickinson et al. 1999's, added mass on or off.

Run: python model_form.py
"""

import jax

import wingbeat

K_ROT = 4.12e-3  # N m/rad: the default preset's hover trim
for model in ("mahjoubi2012", "dickinson1999"):
    for added_mass in (False, True):
        params = wingbeat.load_params(overrides={"aero.model": model, "aero.added_mass": added_mass})
        # every form differentiates like the paper's: the lift and d lift / d k_rot through the periodic state,
        # in forward mode (one input: it compiles in about half the time reverse mode takes; forces.py shows
        # jax.grad), one compiled program each (outside jit, each of its scans would compile on its own)
        lift, slope = jax.jit(lambda k: jax.jvp(lambda k: wingbeat.cycle_average(params, k, 0.0).lift, (k,), (1.0,)))(K_ROT)
        print(f"{model}{' + added mass' if added_mass else ''}: lift at k_rot = {K_ROT:g} is "
              f"{float(lift) / params.weight:.3f} weights per wing, d lift / d k_rot = {float(slope):.3g} N per N m/rad")

# the vehicle trims for hover with the form it is given
params = wingbeat.load_params(overrides={"aero.model": "dickinson1999"})
trim = wingbeat.flight_setup(params).trim
print(f"dickinson1999 hover trim: k_rot = {trim.k_rot:.4g} N m/rad, beta = {trim.beta:.4f} rad")
