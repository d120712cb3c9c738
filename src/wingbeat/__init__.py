"""wingbeat: flapping-wing MAV simulation with tunable-impedance wing joints (Mahjoubi & Byl 2012).

The public API (docs/api.md) is imported lazily, so that ``import wingbeat`` and the command line
start without loading JAX; the physics is written for 64-bit floats, which JAX is told before it
is first imported.
"""

import os
import sys

__version__ = "0.1.0"

if "jax" in sys.modules:  # imported before us: switch it now
    sys.modules["jax"].config.update("jax_enable_x64", True)
else:
    os.environ["JAX_ENABLE_X64"] = "1"

_EXPORTS = {
    "load_params": "params", "preset_names": "params", "Params": "params",
    "InputError": "errors", "DivergenceError": "errors",
    "cycle_average": "api", "fly": "api", "Flight": "api", "scenario": "api", "hover": "api", "inputs": "api",
    "get_controller": "api", "flight_setup": "api", "flight_wind": "api", "damping": "api",
    "wind_field": "wind", "WindField": "wind", "wind_at": "wind",
    "rollout": "plant", "flight_state": "plant", "tick": "plant", "Plant": "plant", "Limits": "plant",
    "Inputs": "plant", "Impulse": "plant", "NO_IMPULSE": "plant", "Record": "plant", "FlightState": "plant",
    "clip_command": "plant",
    "Measurement": "controller", "Reference": "controller", "Mahjoubi2012": "controller",
    "make_controller": "controller",
    "Command": "vehicle", "VehicleState": "vehicle",
    "control_authority": "authority", "averaged_plant": "averaged", "rollout_averaged": "averaged",
    "fly_averaged": "averaged", "FullAuthority": "full_authority", "FullAuthorityGains": "full_authority",
    "SplitCycle": "split_cycle", "split_cycle_controller": "split_cycle", "stroke_map": "forcemap",
    "flight_samples": "power", "cycle_power": "power", "stroke_power": "power", "stroke_arms": "power",
    "actuator_power": "comparison",
    "stroke_stability": "api", "stroke_jacobians": "api",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


_SUBMODULES = {"aero", "api", "body", "cache", "calibrate", "controller", "envs", "errors", "flight", "forcemap",
               "joint", "params", "planform", "plant", "plots", "results", "scenarios", "sensitivity", "study", "vehicle",
               "wing", "animate", "wind", "stability", "wind_report", "authority", "averaged", "full_authority",
               "authority_report", "split_cycle", "power", "comparison", "floquet"}


def __getattr__(name):
    if name in _SUBMODULES:  # wingbeat.scenarios and friends without importing them first
        import importlib

        return importlib.import_module(f".{name}", __name__)
    if name in _EXPORTS:
        import importlib

        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'wingbeat' has no attribute {name!r}")


def __dir__():
    return __all__


from .gym_registration import when_gymnasium_loads as _when_gymnasium_loads  # noqa: E402

_when_gymnasium_loads()
