"""Tune the paper's lift-controller gains by gradient descent through the flight (Section 6.2).

The loss is a smooth count of the time the altitude spends outside the 1 cm band that defines
settling, in a 6 s hover-takeoff (1 m climb requested at t = 1 s): each tick adds
sigmoid((|z - 1 m| - 1 cm) / 3 mm), about 1 outside the band and 0 inside.  Its gradient with respect to the gains comes from ``jax.grad``
through ``wingbeat.rollout`` (``checkpoint=True``, the mode meant for reverse-mode gradients).
Before and after, the full 6 s flight is flown and its altitude settling time reported.

The hybrid controller switches between speed and position control, so the loss is only piecewise
smooth and a plain gradient step can overshoot: steps are accepted only if the loss falls.  From the
paper's gains the descent finds a small gain (3.29 s -> 3.25 s on the default preset).
"""

import time

import jax
import jax.numpy as jnp

import wingbeat

GAINS = ("vz_Kp", "z_Kp", "z_Kd")  # the lift controller's speed and position gains (Table 3)
STEPS, RATE = 6, 0.10              # descent steps; each moves the log-gains by at most RATE

params = wingbeat.load_params()
plant, trim, vehicle = wingbeat.hover(params)
paper = wingbeat.get_controller("mahjoubi2012", params)
inputs, impulse = wingbeat.inputs(params, "hover-takeoff", duration_s=6.0)


def with_gains(log_gains):
    return type(paper)(paper.model._replace(**dict(zip(GAINS, jnp.exp(log_gains)))), paper.window)


def loss(log_gains):
    controller = with_gains(log_gains)
    start = wingbeat.flight_state(controller, vehicle, trim, jnp.zeros(3))
    record = wingbeat.rollout(plant, controller, start, inputs, impulse, checkpoint=True)
    error = jnp.abs(record.position[:, 2] - inputs.target[:, 2])
    return jnp.sum(jax.nn.sigmoid((error - 0.01) / 0.003)) * plant.dt  # about the seconds spent outside 1 cm


def settling_time(log_gains):
    return wingbeat.fly(params, "hover-takeoff", controller=with_gains(log_gains)).summary["altitude_settled_s"]


value_and_grad = jax.jit(jax.value_and_grad(loss))
x = jnp.log(jnp.array([getattr(paper.model, g) for g in GAINS]))
before = settling_time(x)
begin = time.perf_counter()
value, grad = value_and_grad(x)
rate = RATE
for i in range(STEPS):  # descent with backtracking: the hybrid controller's mode switches make the loss rough
    trial = x - rate * grad / (jnp.abs(grad).max() + 1e-12)  # each log-gain moves by at most `rate`
    trial_value, trial_grad = value_and_grad(trial)
    accepted = bool(trial_value < value)
    if accepted:
        x, value, grad, rate = trial, trial_value, trial_grad, rate * 1.5
    else:
        rate = rate / 2
    print(f"step {i}: loss {float(value):.3f} s ({'accepted' if accepted else 'rejected, smaller step'}), "
          f"gains {dict(zip(GAINS, [round(float(g), 2) for g in jnp.exp(x)]))}")
seconds = time.perf_counter() - begin
print(f"{STEPS + 1} gradients in {seconds:.1f} s (the first compiles)")
print(f"altitude settled (within 1 cm for good) at {before} s before, {settling_time(x)} s after")
