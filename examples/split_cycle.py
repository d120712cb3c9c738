"""Split-cycle strokes (issue 14): thrust from a faster downstroke on one wing, and the split-cycle
vehicle flying the (1, 1, 1) target seek on its two stroke actuators alone, with their power."""

import wingbeat

for split in (0.5, 0.45):  # the downstroke's fraction of the period: 0.5 is the paper's sinusoid
    p = wingbeat.load_params(overrides={"stroke.split_cycle": split})
    wing = wingbeat.cycle_average(p, 3.7e-3, 0.0)  # one wing, joint at k_rot = 3.7e-3 N m/rad, psi_0 = 0
    print(f"split {split}: lift {wing.lift / p.weight:.3f}, thrust {wing.thrust / p.weight:+.3f} body weights")

params = wingbeat.load_params()
flight = wingbeat.fly(params, "target-seek", controller="split-cycle")  # passive joints, a stroke actuator per wing
amplitude = flight.dataset.amplitude_deg
print(f"split-cycle target seek: arrived at {flight.summary['arrival_time_s']:.2f} s, amplitudes "
      f"{amplitude.min().item():.1f}-{amplitude.max().item():.1f} deg, splits "
      f"{flight.dataset.split.min().item():.3f}-{flight.dataset.split.max().item():.3f}")
power = wingbeat.actuator_power(wingbeat.flight_setup(params, "split-cycle"), params, flight.record)
print(f"stroke power {power['stroke_positive_W_per_N']:.1f} W per N of weight (peak {power['stroke_peak_W_per_N']:.0f}), "
      f"highest stroke harmonic {power['stroke_highest_harmonic']}")
