"""Turbulence valid at hover (issue 26, item 4): MIL-F-8785C's low-altitude scales and Dryden spectra, the
field carried by the mean wind (taylor), a time-correlated field at the vehicle (temporal), and the
default (frozen) field unchanged."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import signal

from wingbeat.errors import InputError
from wingbeat.physics.wind import axes, dryden_filters, low_altitude, sweeping_speed, turbulence, wind_at, wind_field
from wingbeat.sim import scenarios as S
from wingbeat.sim import trim as F
from wingbeat.sim.scenario_config import make_scenario

FT = 0.3048
W20 = 15.0  # m/s, the wind at 20 ft: sigma_w = 1.5 m/s

# MIL-F-8785C low altitude, worked by hand in feet (k = 0.177 + 0.000823 h):
#   h = 50 ft:  k = 0.21815, k^1.2 = 0.16088, k^0.4 = 0.54388: L_u = 310.79 ft = 94.728 m, sigma_u = 2.7580 m/s
#   h = 500 ft: k = 0.58850, k^1.2 = 0.52929, k^0.4 = 0.80891: L_u = 944.66 ft = 287.93 m, sigma_u = 1.8544 m/s
# and the spectra at Omega = 0.01 rad/m (Phi_u = sigma_u^2 2 L_u / pi / (1 + (L_u Omega)^2),
# Phi_v,w = sigma^2 L / pi (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2, one-sided, (m/s)^2 / (rad/m)).
MIL = {  # h [m]: (sigma_u, L_u, L_w, Phi_u, Phi_v, Phi_w at 0.01 rad/m)
    50 * FT: (2.7580, 94.728, 15.240, 241.76, 235.22, 11.151),
    500 * FT: (1.8544, 287.93, 152.40, 67.845, 94.465, 78.778),
}


@pytest.mark.parametrize("h", sorted(MIL))
def test_low_altitude_scales_and_intensities_are_mil_f_8785c(h):
    sigma_u, scale_u, scale_w = MIL[h][:3]
    sigma, scale = low_altitude(h, W20)
    # the hand values carry five digits
    np.testing.assert_allclose(sigma, (sigma_u, sigma_u, 0.1 * W20), rtol=5e-5)
    np.testing.assert_allclose(scale, (scale_u, scale_u, scale_w), rtol=5e-5)


@pytest.mark.parametrize("h", sorted(MIL))
def test_the_forming_filters_have_the_mil_f_8785c_spectra(h):
    """|H_i(j omega)|^2 at omega = V Omega is the spec's Phi_i(Omega) / V, at any speed V."""
    sigma, scale = low_altitude(h, W20)
    omega_spatial = 0.01
    for speed in (3.0, 20.0):
        for (num, den), phi in zip(dryden_filters(sigma, scale, speed), MIL[h][3:]):
            _, response = signal.freqs(num, den, worN=[speed * omega_spatial])
            assert abs(response[0]) ** 2 * speed == pytest.approx(phi, rel=1e-4)  # five-digit hand values


def _acf(x):
    """The autocorrelation at lags 0, 1, ... (by FFT, zero-padded: no wrap-around)."""
    x = x - x.mean()
    spectrum = np.fft.rfft(x, 2 * len(x))
    acov = np.fft.irfft(spectrum * np.conj(spectrum))[: len(x)] / (len(x) - np.arange(len(x)))
    return acov / acov[0]


def _correlation_time(x, dt, level):
    """The lag at which the autocorrelation first falls to ``level``, linear between samples."""
    acf = _acf(x)
    k = int(np.argmax(acf < level))
    return dt * (k - 1 + (acf[k - 1] - level) / (acf[k - 1] - acf[k]))


# per axis (longitudinal, lateral, vertical): the low-altitude case of sigma_u > sigma_w and L_u > L_w
SIGMA, SCALE = (0.6, 0.5, 0.4), (1.0, 1.0, 0.5)


def _seen_at_hover(field, t):
    """The turbulence at a vehicle hovering about 1 m up, wandering by centimetres."""
    wander = 0.03 * jnp.stack([jnp.sin(0.7 * t), jnp.cos(1.3 * t), 1 / 0.03 + jnp.sin(0.4 * t)], axis=-1)
    field = jax.tree_util.tree_map(jnp.asarray, field)  # numpy arrays cannot be indexed by tracers
    return np.asarray(jax.vmap(lambda ti, xi: turbulence(field, ti, xi))(t, wander))


def test_hover_in_temporal_turbulence_has_the_dryden_variance_and_correlation_times():
    """No mean wind, the temporal model: at the vehicle, each component has variance sigma_i^2 and the
    Dryden autocorrelation in time with T_i = L_i / sigma (sigma the rms of the three): longitudinal
    exp(-tau / T) falls to 1/e at T, lateral and vertical (1 - tau / (2 T)) exp(-tau / T) to e^-1 / 2.
    2e4 s is 1e4 of the longest T: over seeds 5-12 the estimates scatter by 3 % (6 % at worst), the
    bound is 10 % (and the draw is seeded, so the same numbers on any machine).  The frozen
    field carried at the fictitious 1 m/s, read at the same hovering vehicle, fails the same check."""
    dt, duration = 0.05, 20000.0
    sweep = math.sqrt(sum(s * s for s in SIGMA) / 3)
    assert sweeping_speed((0.0, 0.0, 0.0), SIGMA) == pytest.approx(sweep, rel=1e-15)
    # with a mean wind W: V = sqrt(|W|^2 + sigma^2); by hand, |(3, 4, 0)|^2 = 25 and sigma (1, 2, 2) has rms^2 = 3
    assert sweeping_speed((3.0, 4.0, 0.0), (1.0, 2.0, 2.0)) == pytest.approx(math.sqrt(28.0), rel=1e-15)
    t = jnp.arange(0.0, duration, dt)
    levels = (math.exp(-1), math.exp(-1) / 2, math.exp(-1) / 2)
    seen = {}
    for model in ("temporal", "frozen"):
        field = wind_field(sigma=SIGMA, scale=SCALE, duration=duration, dt=dt, seed=8, model=model, heading_deg=20.0)
        seen[model] = _seen_at_hover(field, t) @ axes(np.asarray(field.advection)).T  # (lon, lat, vertical)
    for i in range(3):
        u = seen["temporal"][:, i]
        assert u.var() == pytest.approx(SIGMA[i] ** 2, rel=0.1), i
        assert _correlation_time(u, dt, levels[i]) == pytest.approx(SCALE[i] / sweep, rel=0.1), i
        # the frozen field's time scale is L / (1 m/s), half the temporal one here
        assert _correlation_time(seen["frozen"][:, i], dt, levels[i]) < 0.7 * SCALE[i] / sweep, i


def test_temporal_turbulence_is_one_time_series_everywhere():
    field = wind_field(sigma=0.4, scale=1.5, duration=3.0, seed=1, model="temporal")
    at = lambda t, x: np.asarray(turbulence(field, t, jnp.asarray(x, float)))  # noqa: E731
    for t in (0.3, 1.234, 2.9):
        np.testing.assert_array_equal(at(t, (0.0, 0.0, 1.0)), at(t, (3.0, -2.0, 0.5)))  # exactly: tau = t
    assert np.abs(at(0.3, (0, 0, 1)) - at(1.2, (0, 0, 1))).max() > 1e-3


def test_taylor_turbulence_is_carried_by_the_mean_wind():
    """What is seen at x at t is seen at x + W s at t + s (W the steady wind, whatever turbulence_speed),
    and the longitudinal component decorrelates in L / |W| at a fixed point."""
    steady = np.array([3.0, -4.0, 0.0])  # 5 m/s, much more than sigma
    field = wind_field(steady=steady, sigma=0.3, scale=2.0, speed=1.0, duration=2.0, dt=0.01, seed=2, model="taylor")
    np.testing.assert_array_equal(np.asarray(field.advection), steady)
    at = lambda t, x: np.asarray(turbulence(field, t, jnp.asarray(x, float)))  # noqa: E731
    x0 = np.array([0.1, 0.2, 1.0])
    for t, s in ((0.5, 0.13), (1.2, 0.37)):
        np.testing.assert_allclose(at(t + s, x0 + steady * s), at(t, x0), rtol=0, atol=1e-12)
        assert np.abs(at(t + s, x0) - at(t, x0)).max() > 1e-3
    long = wind_field(steady=steady, sigma=0.3, scale=2.0, duration=2000.0, dt=0.01, seed=2, model="taylor")
    u = np.asarray(long.turbulence) @ (steady / 5.0)
    assert _correlation_time(u, 0.01, math.exp(-1)) == pytest.approx(2.0 / 5.0, rel=0.1)  # 5000 T: ~2 % scatter
    with pytest.raises(InputError, match="mean wind"):  # the user's mistake: one line from the CLI, not a traceback
        wind_field(sigma=0.3, model="taylor")


def _legacy_field(steady, sigma, scale, speed, duration, dt, seed, margin_m=5.0, heading_deg=0.0):
    """The frozen field as it was built before the turbulence models (commit 78f546f), for the bits."""
    steady = np.asarray(steady, float)
    h = math.radians(heading_deg)
    direction = steady if np.linalg.norm(steady) > 0 else np.array([math.cos(h), math.sin(h), 0.0])
    advection = speed * direction / np.linalg.norm(direction)
    extra = margin_m / speed
    n = math.ceil((duration + 2 * extra) / dt) + 1
    T = scale / speed
    forms = [([sigma * math.sqrt(2 * scale / (math.pi * speed))], [T, 1.0]),
             ([sigma * math.sqrt(scale / (math.pi * speed)) * math.sqrt(3) * T, sigma * math.sqrt(scale / (math.pi * speed))],
              [T * T, 2 * T, 1.0])]
    lead = math.ceil(20 * T / dt)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
    white = rng.standard_normal((lead + n, 3)) * math.sqrt(math.pi / dt)
    out = np.empty((n, 3))
    for i, (num, den) in enumerate((forms[0], forms[1], forms[1])):
        b, a, _ = signal.cont2discrete((num, den), dt, method="zoh")
        out[:, i] = signal.lfilter(np.ravel(b), a, white[:, i])[lead:]
    return out @ axes(advection), -extra, advection


def test_the_default_turbulence_is_the_frozen_field_of_before_to_the_bit(params):
    """A scenario that does not name a model gets the field of before, and reads it as before."""
    setup = F.setup(params)
    for fields in ({"wind_m_s": (0.2, 0.1, 0.0), "turbulence_m_s": 0.3, "turbulence_scale_m": 0.7, "seed": 3},
                   {"turbulence_m_s": 0.4, "turbulence_heading_deg": 30.0, "turbulence_speed_m_s": 2.0, "seed": 1}):
        sc = make_scenario(name="hover-takeoff", duration_s=1.0, **fields)
        field = S.wind(setup, sc)
        series, t0, advection = _legacy_field(sc.wind_m_s, sc.turbulence_m_s, sc.turbulence_scale_m,
                                              sc.turbulence_speed_m_s, 1.0, setup.controller.dt, sc.seed,
                                              heading_deg=sc.turbulence_heading_deg)
        np.testing.assert_array_equal(np.asarray(field.turbulence), series)
        np.testing.assert_array_equal(np.asarray(field.advection), advection)
        assert float(field.turbulence_t0) == t0
        for t, x in ((0.25, (0.1, -0.2, 1.0)), (0.77, (0.0, 0.3, 0.9))):
            x = jnp.asarray(x)
            tau = t - jnp.dot(x, field.advection) / jnp.dot(field.advection, field.advection)  # the old lookup
            old = turbulence(field, tau, jnp.zeros(3))  # at the origin, tau - 0 is tau
            np.testing.assert_array_equal(np.asarray(turbulence(field, t, x)), np.asarray(old))


def test_a_hover_in_temporal_low_altitude_turbulence_sees_the_series_wherever_it_drifts(params):
    """A flight: the wind recorded at the vehicle is the field's one time series, not a function of
    where the vehicle has drifted to; MIL-F-8785C's rules set its levels."""
    setup = F.setup(params)
    sc = make_scenario(name="perturbation", duration_s=1.0, event_time_s=0.2, seed=2, turbulence_model="temporal",
                       turbulence_altitude_m=2.0, turbulence_wind_6m_m_s=4.0)
    field = S.wind(setup, sc)
    sigma, scale = low_altitude(2.0, 4.0)
    assert sigma[0] > sigma[2] == pytest.approx(0.4) and scale[2] == 2.0 and scale[0] > 5 * scale[2]
    rec, _ = S.fly(setup, sc)
    t = np.arange(rec.wind.shape[0]) * setup.controller.dt
    drift = np.linalg.norm(rec.position - rec.position[0], axis=1).max()
    assert drift > 1e-3  # the blow moves it: a frozen field would be read elsewhere
    here = np.stack([np.asarray(wind_at(field, ti, (0.0, 0.0, 0.0))) for ti in t])
    np.testing.assert_allclose(rec.wind, here, rtol=0, atol=1e-12)  # the same lookups, in another program


@pytest.mark.parametrize("args, flag", [
    (["--turbulence-model", "hover"], "--turbulence-model"),
    (["--turbulence-model", "taylor", "--turbulence", "0.3"], "--turbulence-model"),
    (["--turbulence-altitude", "2"], "--turbulence-altitude"),
    (["--turbulence-altitude", "400", "--turbulence-wind-6m", "5"], "--turbulence-altitude"),
    (["--turbulence-altitude", "2", "--turbulence-wind-6m", "5", "--turbulence", "0.2"], "--turbulence"),
])
def test_bad_turbulence_options_are_one_line_and_exit_2(tmp_path, capsys, args, flag):
    from wingbeat.cli import main

    assert main(["fly", "hover-takeoff", "--out", str(tmp_path), "--duration", "1", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err and "Traceback" not in err, err


def test_the_config_file_sets_the_turbulence_model(tmp_path):
    from wingbeat.errors import InputError
    from wingbeat.sim.scenario_config import flight_fields

    fields = flight_fields({"wind": {"turbulence_model": "temporal", "turbulence_altitude_m": 3.0,
                                     "turbulence_wind_6m_m_s": 5.0}})
    sc = make_scenario(name="hover-takeoff", **fields)
    assert (sc.turbulence_model, sc.has_wind) == ("temporal", True)
    with pytest.raises(InputError, match="turbulence_speed_m_s"):
        make_scenario(name="hover-takeoff", turbulence_model="temporal", turbulence_speed_m_s=2.0, turbulence_m_s=0.1)
