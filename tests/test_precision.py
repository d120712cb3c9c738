"""Float32 flights and environments (numerics.precision) against float64, and the two in one process."""

import jax
import numpy as np
import pytest

import wingbeat
from wingbeat.params import with_overrides
from wingbeat.sim.envs import GymVectorEnv
from wingbeat.sim.scenarios import fly, fly_batch, make_scenario, summarize

from tolerances import FLOAT32_M, close_in_float32

FLOAT32 = {"numerics": {"precision": "float32"}}


def test_a_float32_seek_flies_the_float64_one_and_leaves_float64_untouched(params):
    seek = make_scenario(name="target-seek", duration_s=2.0)
    before, _ = fly(wingbeat.flight_setup(params), seek)
    single, _ = fly(wingbeat.flight_setup(with_overrides(params, **FLOAT32)), seek)
    after, _ = fly(wingbeat.flight_setup(params), seek)
    assert single.position.dtype == np.float32 and before.position.dtype == np.float64
    assert not single.crash.any() and np.linalg.norm(single.position[-1]) > 0.1  # it flew towards the target
    close_in_float32(before, single)
    float32 = wingbeat.flight_setup(with_overrides(params, **FLOAT32))
    assert summarize(float32, seek, single, 0.0)["precision"] == "float32"  # summary.json says how it was flown
    assert summarize(wingbeat.flight_setup(params), seek, before, 0.0)["precision"] == "float64"
    for name in ("position", "angles", "k_rot", "psi_0"):  # float32 in the same process changed no float64 bit
        np.testing.assert_array_equal(getattr(before, name), getattr(after, name), err_msg=name)


def test_float32_batches_fly_the_float64_ones(params):
    flights = [make_scenario(name="target-seek", duration_s=1.0, seed=s, noise_pos_mm=0.5 * s) for s in range(2)]
    wide, narrow = (fly_batch(wingbeat.flight_setup(p), flights) for p in (params, with_overrides(params, **FLOAT32)))
    assert narrow.position.dtype == np.float32 and not narrow.crash.any()
    close_in_float32(wide, narrow)
    setups = [wingbeat.flight_setup(p) for p in (params, with_overrides(params, **FLOAT32))]
    for a, b in zip(*(jax.tree_util.tree_leaves(setup.trim) for setup in setups)):
        np.testing.assert_array_equal(a, b)  # one float64 trim, from one cache entry, for both


def test_float32_environments_step_like_float64(params):
    kw = dict(start_speed_mps=0.0, start_tilt_deg=0.0)  # no random start: float32 draws other numbers
    out = {}
    for precision in ("float32", "float64"):
        envs = GymVectorEnv(2, params=with_overrides(params, numerics={"precision": precision}), **kw)  # env.jit inside
        envs.reset(seed=0)
        for _ in range(50):
            obs, *_ = envs.step(np.full((2, 5), 0.3))
        out[precision] = np.asarray(envs.state.flight.vehicle.body.position), obs
    position, obs = out["float32"]
    assert position.dtype == np.float32 and np.isfinite(obs).all()
    assert obs.flags.writeable  # a copy, not JAX's read-only buffer (PyTorch warns on those)
    assert np.abs(position - out["float64"][0]).max() < FLOAT32_M
    assert np.abs(out["float64"][0]).max() > 1e-3  # the actions moved it: a comparison of something


def test_an_unknown_precision_is_refused_naming_the_field():
    with pytest.raises(wingbeat.InputError, match="numerics.precision"):
        wingbeat.load_params(overrides={"numerics.precision": "float16"})
    with pytest.raises(wingbeat.InputError, match="numerics.precision"):
        wingbeat.precision_scope("float16")
