"""Every example in examples/ runs, as a user would run it, in a fresh folder."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parent.parent / "examples"
EXPECT = {  # a line each example must print: what it shows
    "forces.py": "d lift / d k_rot",
    "fly_in_pieces.py": "the pieces fly the rollout's flight: True",
    "fly_target_seek.py": "arrived at",
    "batch_flights.py": "distance from the target after 4 s",
    "pd_controller.py": "crashed: False",
    "tune_lift_gains.py": "altitude settled",
    "gym_hover.py": "rewards after one step",
    "train_ars.py": "beat the zero action: True",
    "study_trajectories.py": "horizontal drift up to",
    "control_authority.py": "directly controllable: F_x, F_z, M_x, M_y, M_z | not: F_y",
    "averaged_model.py": "64 averaged flights of 6 s in",
    "full_authority.py": "full-authority to (-1, 1, 0.5): error at 7 s 0.0",
    "gusty_hover.py": "flapping counter-force dF_x/du = -0.0",
    "split_cycle.py": "split-cycle target seek: arrived at 4.",
    "stability.py": "for design: do not design on the averaged model: it misses an instability: lateral: roll, roll rate (+3.",
    "stroke_power.py": "added mass inertia 7.8",
    "model_form.py": "dickinson1999 hover trim: k_rot = 0.005",
    "train_ppo.py": "beats zero action and random",
    "physical_flight.py": "crashed: False",
    "turbulent_hover.py": "correlation time 1.9",
    "float32_flights.py": "float32 against float64: positions within 0.0",  # under 0.1 mm
    "quick_compile.py": "compiled with the quick settings: True",
    "compile_log.py": "slowest to compile: jit(<lambda>)",
    "vector_env_cores.py": f" envs on {os.cpu_count() or 1} devices ({os.cpu_count() or 1} cores)",  # divided among all
}
ARGS = {"train_ppo.py": ["--steps", "512", "--envs", "2", "--episodes", "1"]}  # a tiny budget: it runs, not learns
NEEDS = {"train_ppo.py": "stable_baselines3"}  # the optional extra 'rl'


def test_every_example_is_listed():
    assert sorted(EXPECT) == sorted(p.name for p in EXAMPLES.glob("*.py"))


@pytest.mark.parametrize("name", sorted(EXPECT))
def test_example_runs(name, tmp_path):
    if name in NEEDS:
        pytest.importorskip(NEEDS[name])
    env = {**os.environ, "PYTHONPATH": str(EXAMPLES), "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, str(EXAMPLES / name), *ARGS.get(name, [])], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert EXPECT[name] in out.stdout
