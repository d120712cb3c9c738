"""Fly the paper's 3-D target seek (Section 7.3) with its controller; look at the result."""

import wingbeat

params = wingbeat.load_params()
flight = wingbeat.fly(params, "target-seek", target_m=(1.0, 1.0, 1.0), duration_s=6.0)

s = flight.summary
print(f"reoriented at {s['reorient_time_s']} s, arrived at {s['arrival_time_s']} s, "
      f"final error {s['final_error_m']:.3f} m, crashed: {s['crashed']}")

ds = flight.dataset                      # xarray: one sample per 10 ms control tick
print("altitude at t = 3 s:", float(ds.position.sel(time=3.0, axis="z")), "m")
flight.plot("target_seek.png")           # the eight panels of the paper's Figs 15-16
flight.save("target-seek")               # trajectory.nc, figure.png, summary.json, as `wingbeat fly` writes
