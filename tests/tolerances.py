"""The tests' float tolerances, and why each holds on another CPU.

One ulp of a float64 near 1 is 2.2e-16.  Another x86_64 machine rounds the same program differently:
XLA contracts a * b + c into one fused multiply-add where the CPU has FMA (two roundings where it has
not); the vector width (SSE, AVX2, AVX-512) changes the order of XLA's reductions and how a vmapped
batch is laid out; sin, cos, exp and atan2 are XLA's or libm's approximations, each a few ulps off, not
the same few everywhere.  So a float from compiled code is known to about an ulp per operation, not to
the bit, except against itself.  Hence four kinds of comparison:

SAME_PROGRAM: no tolerance, np.testing.assert_array_equal.  The same compiled program (or the same
    operations one at a time) on the same inputs, on one machine, in one run, gives the same bits:
    XLA:CPU is deterministic.  So are the values no rounding touches, on any CPU: 0 * x = 0, x + 0 = x,
    x - x = 0, min / max / clip, a copy, a decimal read from text, a float stored and read back.
FORMULA: relative.  A closed form of n operations, in the code and again by hand, differs by about n
    ulps (a few more per transcendental) times its condition number.  Not for a round-off residue where
    terms cancel (a "zero" of 1e-17): that takes an absolute tolerance, FORMULA times the terms' size.
PROGRAMS: two DIFFERENT programs integrating the same motion (a vmapped batch against a single flight,
    the paired (left, right) layout against one wing at a time, the compiled rollout against a NumPy
    RK4) round differently at every step, and the dynamics may amplify it.  FLIGHT_M and STEPS_REL are
    set from measurements, on this machine's AVX2 + FMA and again with XLA_FLAGS=--xla_cpu_max_isa=SSE4_2
    (no FMA, 2-wide vectors: another CPU, as far as XLA is concerned), at 1000 times or more the largest.
SOLVER: an iterative solve stops at its own tolerance (the periodic wing state at numerics.periodic_tol,
    the trim's Newton step at 1e-10 of the solution), which may leave far more than round-off: such a
    comparison's tolerance follows from the solve's, and its comment says so.
"""

FORMULA = 1e-12
"""Relative: a closed form in compiled code against the same formula by hand.  4500 ulps: room for
tens of operations conditioned up to ~100 (the tests' measure 1e-16 to 2e-15)."""

FLIGHT_M = 1e-12
"""Absolute [m], or [rad] for angles: two different programs flying the same flight.  Measured batched
against single: 3e-17 m (1.2 s perturbation), 7e-17 m (windy, 1 s), 1.1e-16 m (averaged model, 2 s),
1e-18 m (the averaged rollout against a NumPy RK4, 0.1 s); with SSE4.2 at most 4e-17 m.  Even one program
on the two instruction sets, its trim solved on each, differs by only 1.2e-15 m after 1.2 s.  1e-12 m is
800 times that and 9000 times the largest batched difference, and far below anything physical: halving
the integration step moves a flight by 1e-4 m."""

STEPS_REL = 1e-11
"""Relative, with an absolute STEPS_REL / 10 for components near zero: two different programs taking the
same few steps of the state (paired wings against one at a time, 5 body steps: measured at most 2.6e-15
of each component with AVX2, 1.8e-15 with SSE4.2).  3800 times that; the two layouts' formulas differing
by even 1e-10 of a component is still caught."""


FLOAT32_M, FLOAT32_RAD = 1e-3, 1.7453292519943295e-3
"""Absolute [m] and [rad] (1 mm, 0.1 deg): a flight in float32 against the same flight in float64, issue 25's
limits.  Float32 rounds at 6e-8 relative; measured on 6 s target seeks to (1, 1, 1): 0.018 mm and 2e-4 deg
(mahjoubi2012, the paper's controller), 0.004 mm and 0.005 deg (wingbeat-physical, its periodic
controller).  The tests' short flights stay far inside, on any CPU.  Only under a controller that
stabilises the vehicle: wingbeat-physical under the paper's breaks its left-right symmetry from round-off
and tilts over, at 0.55 s from float32's, at 1 s from float64's."""


def close_in_float32(wide, narrow):
    """Two records of one flight, in float64 and in float32, within FLOAT32_M and FLOAT32_RAD."""
    import numpy as np

    assert np.abs(wide.position - narrow.position).max() < FLOAT32_M
    assert np.abs(wide.angles - narrow.angles).max() < FLOAT32_RAD
