"""Stability of the hovering orbit: Floquet modes of the stroke-to-stroke map, beside the averaged model's.

Run: python stability.py
"""

import numpy as np

import wingbeat

params = wingbeat.load_params("wingbeat-physical")
report = wingbeat.stroke_stability(params)
worst = report["modes"][0]
print(f"least stable mode: {worst['growth_rate_per_s']:+.2f} +- {abs(worst['frequency_rad_s']):.2f}j 1/s "
      f"({worst['description']})")
for row in report["comparison"][:2]:
    a, f = row["averaged"], row["full"]
    print(f"  averaged model {a['growth_rate_per_s']:+.2f} 1/s against the full model's {f['growth_rate_per_s']:+.2f}: "
          f"{'holds' if row['holds'] else 'does not hold'} ({f['description']})")
print(f"for design: {report['averaged_model_for_design']['statement']}")

# the Jacobians a stroke-to-stroke controller design starts from
smap = wingbeat.stroke_jacobians(params)
print(f"A {smap.A.shape}, B {smap.B.shape}; spectral radius of A {np.abs(np.linalg.eigvals(smap.A)).max():.3f} per stroke")
