"""The stroke-averaged vehicle: many noisy target seeks in one call, in a fraction of a second.

Run: python averaged_model.py
"""

import time

import numpy as np

import wingbeat

params = wingbeat.load_params()
seeks = [wingbeat.scenario("target-seek", noise_pos_mm=2.0, noise_ang_deg=1.0, seed=i) for i in range(64)]
controller = wingbeat.get_controller("mahjoubi2012", params)
wingbeat.fly_averaged(params, seeks, controller)  # compile
begin = time.perf_counter()
record = wingbeat.fly_averaged(params, seeks, controller)  # one batched call
seconds = time.perf_counter() - begin
error = np.linalg.norm(record.position[:, -1] - np.array([1.0, 1.0, 1.0]), axis=1)
print(f"64 averaged flights of 6 s in {seconds:.2f} s; within 5 cm at 6 s: {np.mean(error < 0.05):.0%}")

roll = np.degrees(np.abs(record.angles[..., 0])).max()
print(f"largest roll over all 64: {roll:.2f} deg (the paper's controller hardly rolls; see full_authority.py)")
