"""Blade-element integrals of Eqs 23-25 and 27."""

import math

import numpy as np
import pytest

from wingbeat.params import PlanformTable, Wing
from wingbeat.physics.planform import Planform, blade_element_constants


@pytest.mark.parametrize("a", [0.1, 0.27, 0.5])
def test_rectangle_closed_form(a):
    """c = a R: (1/2) int c r^2 = a/6, (pi/2) int c^2 r = pi a^2/4, z_CoP = f a."""
    const = blade_element_constants(Planform.rectangle(a), math.pi, 0.25)
    # QUADPACK integrates a polynomial exactly but for round-off (~1e-15): 1e-10 is far above any CPU's
    assert math.isclose(const.translational, a / 6, rel_tol=1e-10)
    assert math.isclose(const.rotational, math.pi * a**2 / 4, rel_tol=1e-10)
    assert math.isclose(const.z_cop, 0.25 * a, rel_tol=1e-10)


def test_triangle_closed_form():
    """c = a (1 - r): int c r^2 = a/12, int c^2 r = a^2/12, int c^2 r^2 = a^2/30."""
    a = 0.4
    const = blade_element_constants(Planform.from_function(lambda r: a * (1 - r)), 2.0, 0.5)
    assert math.isclose(const.translational, a / 24, rel_tol=1e-9)
    assert math.isclose(const.rotational, a**2 / 12, rel_tol=1e-9)
    assert math.isclose(const.z_cop, 0.5 * (a**2 / 30) / (a / 12), rel_tol=1e-9)


def test_table_planform_matches_the_function_it_samples():
    r = np.linspace(0, 1, 401)
    table = Planform.from_table(r, 0.3 * np.sin(np.pi * r) + 0.05)
    exact = Planform.from_function(lambda x: 0.3 * np.sin(np.pi * x) + 0.05)
    a = blade_element_constants(table, math.pi, 0.25)
    b = blade_element_constants(exact, math.pi, 0.25)
    assert np.allclose([a.translational, a.rotational, a.z_cop], [b.translational, b.rotational, b.z_cop], rtol=1e-4)


def test_shipped_planform_reproduces_the_papers_constants():
    """Eqs 23, 25, 27 print 0.0442, 0.0595 and 0.0673: within 2 % (here far better)."""
    const = blade_element_constants(Planform.from_wing(Wing()), math.pi, 0.25)
    for got, paper in ((const.translational, 0.0442), (const.rotational, 0.0595), (const.z_cop, 0.0673)):
        assert abs(got / paper - 1) < 0.02


def test_wing_config_accepts_a_table():
    wing = Wing(planform=PlanformTable(r=[0.0, 1.0], c=[0.27, 0.27]))
    const = blade_element_constants(Planform.from_wing(wing), math.pi, 0.25)
    assert math.isclose(const.translational, 0.27 / 6, rel_tol=1e-9)
    with pytest.raises(ValueError):
        PlanformTable(r=[0.0, 0.5, 0.4], c=[0.1, 0.1, 0.1])
