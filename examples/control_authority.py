"""What the five tunable-impedance inputs can command at hover: the wrench Jacobian and its SVD.

Run: python control_authority.py   (or: wingbeat authority --out authority/)
"""

import wingbeat

params = wingbeat.load_params()
result = wingbeat.control_authority(params)
inputs, wrench = result["inputs"], result["wrench"]
print("cycle-mean wrench per actuator half range (body weights; moments in weight x R_0):")
print(" " * 6 + "".join(f"{name:>12}" for name in inputs))
for name, row in zip(wrench, result["scaled_jacobian"]):
    print(f"{name:6}" + "".join(f"{v:+12.4f}" for v in row))
print("singular values:", ", ".join(f"{v:.3f}" for v in result["singular_values"]))
direct = [name for name, axis in result["axes"].items() if axis["direct"]]
print("directly controllable:", ", ".join(direct), "| not:", ", ".join(n for n in wrench if n not in direct))
