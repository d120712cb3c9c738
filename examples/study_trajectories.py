"""Keep every flight of a small noise study (`--keep-trajectories`) and look at the paths with xarray.

The study writes each chunk of flights into study/trajectories.zarr as it finishes; an interrupted
study, run again, fills in only the flights that are missing."""

import subprocess
import sys

import xarray as xr

subprocess.run([sys.executable, "-m", "wingbeat", "study", "noise", "--noise-pos", "0,3", "--noise-ang", "0",
                "--runs", "2", "--scenario", "hover-takeoff", "--duration", "1.5", "--out", "study",
                "--keep-trajectories"], check=True)

paths = xr.open_zarr("study/trajectories.zarr")  # every variable of trajectory.nc, with a leading flight axis
print(paths.position.dims, "for", paths.sizes["flight"], "flights")
xy = paths.position.sel(axis=["x", "y"]).compute()    # read from the store now (lazy until here)
drift = ((xy**2).sum("axis") ** 0.5).max("time")       # farthest horizontal excursion of each flight
worst = drift.groupby("noise_pos_mm").max()
for level in worst.noise_pos_mm.values:
    print(f"position noise {level:g} mm: horizontal drift up to {float(worst.sel(noise_pos_mm=level)) * 1e3:.2f} mm")
