"""The import paths of before the package was put in folders (issue 22), kept working with a warning.

``import wingbeat.scenarios`` gives the module ``wingbeat.sim.scenarios`` itself (the same object:
patching an attribute through either name patches both) and warns once, with a DeprecationWarning
naming the new path.  There are no files at the old paths: a finder on ``sys.meta_path`` answers
for the names in ``MOVED`` (installed by ``wingbeat/__init__``), so that every moved file keeps its
history as a rename.  A module whose contents went to several new ones is a view of them
(:class:`_Split`).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

# old path: new path, or the new paths of a module that was split (the first one holds the rest)
MOVED: dict[str, str | tuple[str, ...]] = {
    "wingbeat.joint": "wingbeat.physics.joint",
    "wingbeat.aero": "wingbeat.physics.aero",
    "wingbeat.planform": "wingbeat.physics.planform",
    "wingbeat.wing": "wingbeat.physics.wing",
    "wingbeat.body": "wingbeat.physics.body",
    "wingbeat.vehicle": "wingbeat.physics.vehicle",
    "wingbeat.wind": "wingbeat.physics.wind",
    "wingbeat.controller": ("wingbeat.control.mahjoubi2012", "wingbeat.control.protocol", "wingbeat.control.registry"),
    "wingbeat.full_authority": "wingbeat.control.full_authority",
    "wingbeat.split_cycle": "wingbeat.control.split_cycle",
    "wingbeat.plant": "wingbeat.sim.plant",
    "wingbeat.flight": "wingbeat.sim.trim",
    "wingbeat.scenarios": "wingbeat.sim.scenarios",
    "wingbeat.scenario_config": "wingbeat.sim.scenario_config",
    "wingbeat.envs": "wingbeat.sim.envs",
    "wingbeat.plots": "wingbeat.figures.plots",
    "wingbeat.animate": "wingbeat.figures.animate",
    "wingbeat.forcemap": "wingbeat.analysis.forcemap",
    "wingbeat.authority": "wingbeat.analysis.authority",
    "wingbeat.averaged": "wingbeat.analysis.averaged",
    "wingbeat.stability": "wingbeat.analysis.stability",
    "wingbeat.power": "wingbeat.analysis.power",
    "wingbeat.calibrate": "wingbeat.analysis.calibrate",
    "wingbeat.study": "wingbeat.studies.study",
    "wingbeat.sensitivity": "wingbeat.studies.sensitivity",
    "wingbeat.reproduce": "wingbeat.report.reproduce",
    "wingbeat.authority_report": "wingbeat.report.authority",
    "wingbeat.wind_report": "wingbeat.report.wind",
    "wingbeat.comparison": "wingbeat.report.ti_vs_sc",
}


def _caller_level() -> int:
    """The warning's stacklevel: the first frame outside the import machinery, this module and the
    package's ``__getattr__`` (``warnings`` itself skips the importlib frames, uncounted)."""
    frame, level = sys._getframe(1), 1
    while frame is not None and (frame.f_code.co_filename.startswith("<frozen importlib")
                                 or frame.f_code.co_filename in (__file__, importlib.__file__)
                                 or frame.f_globals.get("__name__") == "wingbeat"):
        if not frame.f_code.co_filename.startswith("<frozen importlib"):
            level += 1
        frame = frame.f_back
    return level


class _Split(types.ModuleType):
    """An old module whose names now live in several modules: reads and writes reach the new ones."""

    def __init__(self, name: str, modules: list[types.ModuleType]):
        super().__init__(name)
        object.__setattr__(self, "_modules", modules)

    def _owner(self, name: str):
        return next((m for m in self._modules if hasattr(m, name)), None)

    def __getattr__(self, name: str):
        owner = self._owner(name)
        if owner is None:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        return getattr(owner, name)

    def __setattr__(self, name: str, value) -> None:
        if name.startswith("__"):  # the import system's own attributes
            object.__setattr__(self, name, value)
        else:
            setattr(self._owner(name) or self._modules[0], name, value)

    def __dir__(self):
        return sorted({n for m in self._modules for n in dir(m)})


class _OldPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def __init__(self):
        self._specs = {}

    def find_spec(self, name, path=None, target=None):
        return importlib.util.spec_from_loader(name, self) if name in MOVED else None

    def create_module(self, spec):
        new = MOVED[spec.name]
        paths = (new,) if isinstance(new, str) else new
        warnings.warn(f"{spec.name} has moved to {' and '.join(paths)}: import it from there",
                      DeprecationWarning, stacklevel=_caller_level())
        modules = [importlib.import_module(p) for p in paths]
        if len(modules) == 1:
            self._specs[spec.name] = modules[0].__spec__  # the import system sets __spec__ after this: put back
            return modules[0]
        return _Split(spec.name, modules)

    def exec_module(self, module):
        real = self._specs.pop(module.__spec__.name, None)
        if real is not None:
            module.__spec__ = real


def install() -> None:
    if not any(isinstance(f, _OldPaths) for f in sys.meta_path):
        sys.meta_path.append(_OldPaths())


def attribute(name: str):
    """``wingbeat.<name>`` for an old module name (``from wingbeat import scenarios``), or None."""
    return importlib.import_module(f"wingbeat.{name}") if f"wingbeat.{name}" in MOVED else None
