"""The full-authority controller: all five inputs, so a target behind and to the side is flown straight to.

Run: python full_authority.py   (or: wingbeat fly target-seek --target -1,1,0.5 --controller full-authority)
"""

import wingbeat

params = wingbeat.load_params()
flight = wingbeat.fly(params, "target-seek", controller="full-authority", target_m=(-1.0, 1.0, 0.5), duration_s=7.0)
s = flight.summary
print(f"full-authority to (-1, 1, 0.5): error at 7 s {s['final_error_m']:.3f} m, arrival {s['arrival_time_s']} s, "
      f"largest roll {s['max_abs_roll_deg']:.1f} deg (the paper's controller: 1.46 m off at 7 s)")
flight.plot("full_authority.png")
