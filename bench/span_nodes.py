"""How far a body-relative flight moves with the span rule's node count (docs/conventions.md, "How many nodes").

Flies one 6 s target seek with ``numerics.span_nodes`` = 1, 2, 3, 4, 6 and 12 on the default preset (the
paper's controller) and on ``wingbeat-physical`` (its designed controller), and prints each flight's largest
position and attitude difference from the 12-node flight.  About 30 s with the caches warm:

    .venv/bin/python bench/span_nodes.py
"""

from __future__ import annotations

import numpy as np

from wingbeat.control.periodic import design, place_trim
from wingbeat.params import load_params, with_dotted
from wingbeat.sim import scenarios as S
from wingbeat.sim.trim import flight_setup

NODES = (1, 2, 3, 4, 6, 12)


def flights(params, controller_of):
    """{nodes: record} of one target seek per node count."""
    scenario = S.make_scenario(name="target-seek")
    out = {}
    for n in NODES:
        setup = flight_setup(with_dotted(params, {"aero.body_relative": True, "numerics.span_nodes": n}))
        out[n] = S.fly(setup, scenario, controller_of(setup))[0]
    return out


def main():
    placed = place_trim(load_params("wingbeat-physical")).params
    designed = design(placed).controller
    for label, params, controller_of in (("default preset, paper's controller", load_params(), S.paper_controller),
                                         ("wingbeat-physical, designed controller", placed, lambda _: designed)):
        recs = flights(params, controller_of)
        ref = recs[NODES[-1]]
        print(f"{label}: 6 s target seek, largest difference from {NODES[-1]} nodes")
        for n in NODES[:-1]:
            position = np.max(np.abs(recs[n].position - ref.position))
            attitude = np.degrees(np.max(np.abs(recs[n].angles - ref.angles)))
            print(f"  {n:2d} nodes: position {position * 1e3:8.3f} mm, attitude {attitude:7.4f} deg")


if __name__ == "__main__":
    main()
