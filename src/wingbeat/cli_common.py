"""What the command line's modules (cli.py, cli_studies.py) share: the parameter options and the
warning for values far outside their plausible range."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

PresetOpt = Annotated[str, typer.Option("--preset", help="parameter preset (see `wingbeat params --list`)")]
ConfigOpt = Annotated[Optional[Path], typer.Option("--config", help="TOML file of parameter overrides")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="NAME=VALUE override, e.g. wing.J_psi=1e-9")]
ControllerOpt = Annotated[str, typer.Option("--controller", help="controller: mahjoubi2012 (the paper's), full-authority, split-cycle, "
                                                                  "periodic or periodic-split-cycle (designed from the full model: "
                                                                  "wingbeat design), or MODULE:FACTORY, a function of the parameters")]


def _warn_far_outside(values: dict, names: dict[str, str]) -> None:
    """A warning on stderr for each value far outside its plausible range (wingbeat.ranges)."""
    from .ranges import far_outside

    for line in far_outside(values, names):
        typer.echo(f"wingbeat: warning: {line}", err=True)
