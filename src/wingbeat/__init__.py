"""wingbeat: flapping-wing MAV simulation with tunable-impedance wing joints (Mahjoubi & Byl 2012).

The public API (docs/api.md) is imported lazily, so that ``import wingbeat`` and the command line
start without loading JAX; the physics is written for 64-bit floats, which JAX is told before it
is first imported.  The import paths of before the package was put in folders (``wingbeat.scenarios``,
...) still work, with a DeprecationWarning naming the new one (``wingbeat._moved``).
"""

import os
import sys

__version__ = "0.1.0"

if "jax" in sys.modules:  # imported before us: switch it now
    sys.modules["jax"].config.update("jax_enable_x64", True)
else:
    os.environ["JAX_ENABLE_X64"] = "1"

_EXPORTS = {  # public name: the module it lives in
    "load_params": "params", "preset_names": "params", "Params": "params",
    "InputError": "errors", "DivergenceError": "errors",
    "cycle_average": "api", "fly": "api", "Flight": "api", "scenario": "api", "hover": "api", "inputs": "api",
    "get_controller": "api", "flight_setup": "api", "flight_wind": "api", "damping": "api",
    "wind_field": "physics.wind", "WindField": "physics.wind", "wind_at": "physics.wind",
    "rollout": "sim.plant", "advance": "sim.plant", "with_sensors": "sim.plant", "flight_state": "sim.plant", "tick": "sim.plant", "Plant": "sim.plant",
    "Limits": "sim.plant", "Inputs": "sim.plant", "Impulse": "sim.plant", "NO_IMPULSE": "sim.plant",
    "Record": "sim.plant", "FlightState": "sim.plant", "clip_command": "sim.plant",
    "Measurement": "control.protocol", "Reference": "control.protocol",
    "Mahjoubi2012": "control.mahjoubi2012",
    "make_controller": "control.registry",
    "Command": "physics.vehicle", "VehicleState": "physics.vehicle",
    "control_authority": "analysis.authority",
    "averaged_plant": "analysis.averaged", "rollout_averaged": "analysis.averaged",
    "fly_averaged": "analysis.averaged",
    "FullAuthority": "control.full_authority", "FullAuthorityGains": "control.full_authority",
    "SplitCycle": "control.split_cycle", "split_cycle_controller": "control.split_cycle",
    "stroke_map": "analysis.forcemap",
    "flight_samples": "analysis.power", "cycle_power": "analysis.power", "stroke_power": "analysis.power",
    "stroke_arms": "analysis.power", "added_mass_inertia": "analysis.power", "stroke_cost": "analysis.power",
    "actuator_power": "report.ti_vs_sc",
    "stroke_stability": "api", "stroke_jacobians": "api", "design_periodic": "api",
    "Periodic": "control.periodic", "PeriodicDesign": "control.periodic", "place_trim": "control.periodic",
    "sb3_vec_env": "sim.sb3", "FlightEnv": "sim.envs",
    "precision_scope": "sim.precision", "to_precision": "sim.precision",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


_SUBMODULES = {"api", "cache", "errors", "params", "results",
               "physics", "control", "sim", "figures", "analysis", "studies", "report"}


def __getattr__(name):
    moved = _moved_attribute(name)  # an old module path (``from wingbeat import scenarios``), with its warning
    if moved is not None:
        return moved
    if name in _SUBMODULES:  # wingbeat.sim and friends without importing them first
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


from ._moved import attribute as _moved_attribute, install as _install_moved  # noqa: E402
from .gym_registration import when_gymnasium_loads as _when_gymnasium_loads  # noqa: E402

_install_moved()
_when_gymnasium_loads()
