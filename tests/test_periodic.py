"""The periodic LQG designed from the full model (wingbeat.control.periodic) and the physical vehicle it flies.

The flights are the acceptance of issue 23 on wingbeat-physical (full model, body-relative wings): one
batch of 10 s flights (hover, the (1, 1, 1) seek, the 26 directions at 1.2 m, gusts), a hover started
rolled, and three variants of the vehicle through the same design command.
"""

import math

import jax
import numpy as np
import pytest
import scipy.linalg

import wingbeat
from wingbeat.analysis import floquet
from wingbeat.control import periodic as pc
from wingbeat.control.full_authority import directions, hover_roll, seek_scores
from wingbeat.errors import InputError
from wingbeat.params import with_overrides
from wingbeat.sim.scenario_config import make_scenario
from wingbeat.sim.scenarios import fly, fly_batch

from tolerances import close_in_float32

DT = 0.01


def _system(n=4, m=2, seed=0):
    rng = np.random.default_rng(seed)
    A = np.eye(n) + 0.2 * rng.standard_normal((n, n))  # unstable in general
    return A, rng.standard_normal((n, m)), np.diag(rng.uniform(0.5, 2.0, n)), np.diag(rng.uniform(0.5, 2.0, m))


def test_one_phase_lqr_and_kalman_are_the_textbook_ones():
    A, B, Q, R = _system()
    K, P = pc.periodic_lqr([A], [B], Q, R)
    X = scipy.linalg.solve_discrete_are(A, B, Q, R)  # an independent solver
    np.testing.assert_allclose(P[0], X, rtol=1e-8)
    np.testing.assert_allclose(K[0], np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A), rtol=1e-8)
    C, W, V = B.T, Q, R  # the dual problem: the filter's prior covariance solves the transposed equation
    L = pc.periodic_kalman([A], C, W, V)
    S = scipy.linalg.solve_discrete_are(A.T, C.T, W, V)
    np.testing.assert_allclose(L[0], S @ C.T @ np.linalg.inv(C @ S @ C.T + V), rtol=1e-7)


def test_periodic_lqr_solves_the_riccati_recursion_at_every_phase_and_stabilises():
    (A0, B0, Q, R), (A1, B1, _, _), (A2, B2, _, _) = (_system(seed=s) for s in (1, 2, 3))
    A, B = [A0, A1, A2], [B0, B1, B2]
    K, P = pc.periodic_lqr(A, B, Q, R)
    for i in range(3):  # P_i = Q + A_i' P_{i+1} (A_i - B_i K_i), K_i = (R + B_i' P_{i+1} B_i)^-1 B_i' P_{i+1} A_i
        nxt = P[(i + 1) % 3]
        np.testing.assert_allclose(K[i], np.linalg.solve(R + B[i].T @ nxt @ B[i], B[i].T @ nxt @ A[i]), rtol=1e-7)
        np.testing.assert_allclose(P[i], Q + A[i].T @ nxt @ (A[i] - B[i] @ K[i]), rtol=1e-7)
    assert pc.cycle_multipliers(A).max() > 1.0 > pc.cycle_multipliers(A, B, K).max()


def test_an_unstable_system_without_inputs_has_no_design():
    A, B, Q, R = _system()
    with pytest.raises(InputError, match="cannot be stabilised"):
        pc.periodic_lqr([A], [0.0 * B], Q, R, max_cycles=200)


def test_the_clip_keeps_the_left_right_difference_first():
    lower, upper = np.array([1.0, 1.0, -1.0, -1.0, -0.5]), np.array([3.0, 3.0, 1.0, 1.0, 0.5])
    # the stiffness mean wants 3.4 (over the top) with a difference of +-0.4: the difference is kept
    u = np.asarray(pc.prioritised_clip(np.array([3.8, 3.0, 0.1, -0.3, 0.9]), lower, upper, 0.5))
    np.testing.assert_allclose(u, [3.0, 2.2, 0.1, -0.3, 0.5])
    # a difference beyond its share (0.5 of the half range: +-0.5) is cut to it, the mean kept
    u = np.asarray(pc.prioritised_clip(np.array([2.0, 2.0, 0.9, -0.9, 0.0]), lower, upper, 0.5))
    np.testing.assert_allclose(u, [2.0, 2.0, 0.5, -0.5, 0.0])


@pytest.fixture(scope="module")
def physical():
    """wingbeat-physical through the design command: trim placement, then the periodic LQG."""
    params, d = wingbeat.design_periodic(wingbeat.load_params(preset="wingbeat-physical"))
    return params, d


def test_the_tick_maps_are_one_ticks_derivatives_along_the_orbit(physical):
    """Each tick's A_i, B_i against central differences of one tick's flow (here the third tick: it starts
    mid-stroke, where the wings are mid-rotation), and the orbit tick by tick is the flow's own."""
    params, d = physical
    setup = wingbeat.flight_setup(params)
    tick, n, m = 2, 21, 5
    z = np.concatenate([d.maps.orbit[tick], d.maps.u])
    h = 1e-6 * (1.0 + np.abs(z))  # central differences: error ~ h^2, rounding ~ 1e-16 / h
    orbit = np.hstack([d.maps.orbit, np.tile(d.maps.u, (setup.samples, 1))])
    points = np.concatenate([z + np.diag(h), z - np.diag(h), orbit])  # one compiled batch: x, u and the tick
    ticks = np.concatenate([np.full(2 * (n + m), tick), np.arange(setup.samples)]).astype(float)
    one_tick = jax.jit(jax.vmap(lambda z, i: floquet.flow(setup, z[:n], z[n:], ticks=1, start_tick=i)))
    values = np.asarray(one_tick(points, ticks))
    fd = ((values[:n + m] - values[n + m:2 * (n + m)]) / (2 * h[:, None])).T  # (n, n + m): [A | B]
    jac = np.hstack([d.maps.A[tick], d.maps.B[tick]])
    assert np.abs(fd - jac).max() <= 1e-5 * np.abs(jac).max()
    # periodic: each tick ends where the next starts, and the last where the first does
    np.testing.assert_allclose(values[2 * (n + m):], np.roll(d.maps.orbit, -1, axis=0), rtol=0, atol=1e-9)
    assert d.gains.multipliers[0] < 1.0 < pc.cycle_multipliers(d.maps.A).max()


def _gust(direction_deg, peak):
    a = math.radians(direction_deg)
    return make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=10.0, gust_start_s=1.0, gust_length_s=0.5,
                         gust_m_s=(peak * math.cos(a), peak * math.sin(a), 0.0))


def test_the_physical_vehicle_hovers_seeks_and_rides_gusts(physical):
    params, d = physical
    s = wingbeat.flight_setup(params)
    grid = directions(1.2)
    targets = np.vstack([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], grid, np.zeros((5, 3))])
    flights = ([make_scenario(name="target-seek", target_m=tuple(x), duration_s=10.0) for x in targets[:28]]
               + [_gust(a, 0.5) for a in (0, 90, 180, 270)] + [_gust(45, 1.0)])
    rec = fly_batch(s, flights, controller=d.controller)
    t = np.arange(rec.position.shape[1]) * DT
    err = np.linalg.norm(rec.position - targets[:, None], axis=-1)
    assert not rec.crash.any()
    assert err[0, t >= 2.0].max() < 0.01                         # hover: within 1 cm of the start after 2 s
    assert err[1, t >= 6.0].max() < 0.05 and err[1, (t >= 6.0) & (t <= 7.0)].max() < 0.02  # (1, 1, 1)
    arrival = seek_scores(rec.at(slice(2, 28)), grid, DT)["arrival_s"]
    assert arrival.max() <= 6.0, arrival                        # the 26 directions, each by 6 s
    assert err[28:32].max() < 0.05                              # 0.5 m/s gusts: held within 5 cm
    assert err[32, t >= 1.5 + 3.0].max() < 0.05                 # 1 m/s: back within 5 cm 3 s after it


def test_float32_flies_the_designed_vehicle_as_float64(physical):
    params, d = physical
    seek = make_scenario(name="target-seek", target_m=(1.0, 1.0, 1.0), duration_s=2.0)
    wide, _ = fly(wingbeat.flight_setup(params), seek, controller=d.controller)
    narrow, _ = fly(wingbeat.flight_setup(with_overrides(params, numerics={"precision": "float32"})), seek, controller=d.controller)
    assert narrow.position.dtype == np.float32 and not narrow.crash.any()
    assert np.linalg.norm(narrow.position[-1]) > 0.2  # under way to the target
    close_in_float32(wide, narrow)  # body-relative wings, the periodic controller's matrices: in float32


def test_a_rolled_start_levels_within_a_second(physical):
    params, d = physical
    rec = hover_roll(params, d.controller, roll_deg=2.0, duration_s=2.0)
    t = np.arange(len(rec.crash)) * DT
    assert np.degrees(np.abs(rec.angles[t >= 1.0, 0])).max() < 0.5
    assert not rec.crash.any()


def test_a_later_design_reads_its_tick_maps_from_the_cache(physical, monkeypatch, tmp_path):
    params, d = physical
    setup = wingbeat.flight_setup(params)  # before the cache moves: the trim is kept in this process
    monkeypatch.setenv("WINGBEAT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(pc, "tick_maps", lambda s: d.maps)  # the first process: it linearises (here: the fixture's maps)
    pc.stored_tick_maps(params, "tunable-impedance", setup)

    def again(s):
        raise AssertionError("linearised again")

    monkeypatch.setattr(pc, "tick_maps", again)
    later = pc.design(params)  # a later process: the maps come from the cache
    for a, b in zip(later.maps[:4], d.maps[:4]):
        np.testing.assert_array_equal(a, b)  # JSON keeps every float64 (a file read back, not recomputed)
    # the same maps in, the same design: one program (numpy's Riccati recursion), one machine
    np.testing.assert_array_equal(later.gains.K, d.gains.K)
    with pytest.raises(AssertionError, match="linearised again"):  # another vehicle is another entry
        pc.stored_tick_maps(with_overrides(params, body={"m_body": 1.01 * params.body.m_body}), "tunable-impedance", setup)


@pytest.mark.parametrize("sets", [["body.m_body=3.192e-3"], ["body.length=0.12"], ["wing.R_W=0.088"]],
                         ids=["mass x0.8", "length 12 cm", "R_W x1.1"])
def test_the_same_design_command_flies_variants(sets):
    params, d = wingbeat.design_periodic(wingbeat.load_params(preset="wingbeat-physical", sets=sets))
    c = params.controller
    assert abs(d.maps.u[0] - (c.k_min + 0.6 * (c.k_max - c.k_min))) < 0.03 * c.k_max  # the trim where it was placed
    flights = [make_scenario(name="target-seek", target_m=x, duration_s=5.0) for x in ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))]
    rec = fly_batch(wingbeat.flight_setup(params), flights, controller=d.controller)
    t = np.arange(rec.position.shape[1]) * DT
    err = np.linalg.norm(rec.position - np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])[:, None], axis=-1)
    assert not rec.crash.any()
    assert err[0, t >= 2.0].max() < 0.01 and err[1, t >= 4.5].max() < 0.05


def test_a_vehicle_no_amplitude_can_trim_is_one_clear_error():
    heavy = wingbeat.load_params(preset="wingbeat-physical", sets=["body.m_body=0.02"])
    with pytest.raises(InputError, match="stroke.phi_0_deg: no stroke amplitude"):
        pc.place_trim(heavy, max_trims=4)


@pytest.mark.parametrize("args, named", [
    (["--fraction", "1.5"], "--fraction"),
    (["--tradeoff"], "--tradeoff"),
])
def test_the_design_command_refuses_in_one_line(capsys, args, named):
    from wingbeat.cli import main

    code = main(["design", "--preset", "wingbeat-physical", *args])
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("trim placement:")]
    assert code == 2 and len(err) == 1 and named in err[0] and "Traceback" not in err[0]


def test_the_same_design_flies_the_split_cycle_vehicle(physical):
    params, _ = physical
    d = pc.design(params, scheme="split-cycle")
    assert d.controller.scheme == "split-cycle" and d.maps.A.shape[1:] == (25, 25)
    assert d.gains.multipliers[0] < 1.0 < pc.cycle_multipliers(d.maps.A).max()
    flights = [make_scenario(name="target-seek", target_m=x, duration_s=5.0) for x in ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))]
    rec = fly_batch(wingbeat.flight_setup(params, "split-cycle"), flights, controller=d.controller)
    t = np.arange(rec.position.shape[1]) * DT
    err = np.linalg.norm(rec.position - np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])[:, None], axis=-1)
    assert not rec.crash.any() and rec.command_amplitude is not None
    assert err[0, t >= 2.0].max() < 0.01 and err[1, t >= 4.5].max() < 0.05
