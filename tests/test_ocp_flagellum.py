"""Optimal actuation of a pinned flagellum: convergence, constraints at the solution, replay, sinusoid bound.

Small instances (N = 4, K <= 16) so the file runs in seconds.  Tolerances: IPOPT runs with tol = 1e-8 (its
scaled KKT error), so constraints hold to ~1e-8 at the solution; we allow 1e-6.
"""

import math

import numpy as np
import pytest

import nlink_casadi as nc
import ocp

N = 4
FIL = nc.Filament(N, base="pinned")
SP = 4.0
T = 2 * math.pi / FIL.omega_for_sperm_number(SP)
A = 1.0
CONSTRAINT_TOL = 1e-6  # >> IPOPT's tol 1e-8


@pytest.fixture(scope="module")
def solutions():
    return {K: ocp.optimize_flagellum(FIL, period=T, torque_bound=A, K=K, degree=3) for K in (8, 16)}


@pytest.fixture(scope="module")
def sinusoid():
    return ocp.best_sinusoid(FIL, period=T, torque_bound=A, n_amplitudes=4)


def test_converges_with_periodicity_bounds_and_gauge(solutions):
    res = solutions[16]
    assert res.success, res.message
    assert res.status == "Solve_Succeeded"
    assert np.max(np.abs(res.X_start[-1] - res.X_start[0])) < CONSTRAINT_TOL
    # IPOPT relaxes bounds by bound_relax_factor = 1e-8 (relative)
    assert np.max(np.abs(res.U)) <= A * (1 + 1e-7)
    # gauge: the mean chord lies on +x; sampled independently of the NLP's quadrature
    t = np.linspace(0, T, 2001)
    chord = res.sample(res.problem.points[N, :] - res.problem.points[0, :], t)
    mean_chord = np.mean(chord[:-1], axis=0)  # periodic rectangle rule over one period
    assert abs(mean_chord[1]) < 1e-3 * mean_chord[0]
    # the sampled contact forces satisfy the model (outputs solve S lam = b) at a collocation time
    tk = res.t_coll[5]
    n1 = res.sample(res.problem.forces[0, :], [tk])
    X = res.state([tk])[0]
    _, forces, _ = res.problem.model.outputs(X, tau=res.tau([tk])[0])
    np.testing.assert_allclose(n1, forces[0], rtol=1e-10, atol=1e-12)


def test_optimal_torque_is_bang_bang(solutions):
    # the thrust is a convex quadratic functional of the torque in linear theory, so its maximum over a box
    # of torques is at a vertex: |tau_1| = A almost everywhere
    U = solutions[16].U[:, 0, 0]
    assert np.mean(np.abs(np.abs(U) - A) < 1e-3 * A) >= 0.8


def test_optimum_beats_best_sinusoid(solutions, sinusoid):
    assert sinusoid["at_bound"]  # thrust grows with amplitude here: the best sinusoid uses the whole bound
    amps, thrusts, _ = zip(*sinusoid["table"])
    assert np.all(np.diff(thrusts) > 0)
    res = solutions[16]
    assert res.quantities["thrust"] > sinusoid["thrust"]
    # and independently of collocation: the CVODES replay of the optimal torque
    rep = res.resimulate()
    assert rep.quantities["thrust"] > 1.3 * sinusoid["thrust"]


def test_replay_difference_shrinks_with_K(solutions):
    reps = {K: r.resimulate() for K, r in solutions.items()}
    # piecewise-constant controls: the collocation error is first order in 1/K near the torque switches
    assert reps[16].objective_rel_diff < 0.7 * reps[8].objective_rel_diff
    assert reps[16].state_error < 0.8 * reps[8].state_error
    assert reps[16].objective_rel_diff < 0.1
    # the replayed motion is periodic to the collocation accuracy
    assert reps[16].periodicity_gap < 10 * reps[16].state_error


def test_polynomial_controls_radau_and_legendre_converge_together():
    # two transcriptions of the same problem: the gap between their optima closes as the mesh is refined
    gaps = []
    for K in (6, 12):
        common = {"period": T, "torque_bound": A, "K": K, "degree": 3, "control": "polynomial"}
        radau = ocp.optimize_flagellum(FIL, scheme="radau", **common)
        legendre = ocp.optimize_flagellum(FIL, scheme="legendre", **common)
        assert radau.success and legendre.success
        gaps.append(abs(radau.objective - legendre.objective) / radau.objective)
    assert gaps[1] < 0.7 * gaps[0]
    assert gaps[1] < 0.05


def test_min_power_for_a_sinusoids_thrust_is_that_sinusoid():
    # the sinusoid of amplitude a is feasible for "thrust >= its thrust, |tau| <= A", so the minimum power is at
    # most its power; in linear theory thrust and power are both diagonal in the Fourier harmonics of tau, so the
    # minimiser is a single harmonic: the sinusoid itself (if the fundamental has the best thrust per power)
    a = A / math.sqrt(2)
    sin = ocp.sinusoid_performance(FIL, period=T, amplitude=a)
    res = ocp.optimize_flagellum(FIL, period=T, torque_bound=A, K=12, control="polynomial", objective="power",
                                 min_thrust=sin["thrust"], guess_amplitude=a)
    assert res.success, res.message
    assert res.quantities["thrust"] >= sin["thrust"] * (1 - CONSTRAINT_TOL)
    rep = res.resimulate()
    assert rep.objective_rel_diff < 1e-4  # smooth control: collocation of degree 3 is accurate
    assert rep.quantities["mean_power"] <= sin["mean_power"] * (1 + 1e-4)
    assert rep.quantities["mean_power"] >= sin["mean_power"] * (1 - 1e-3)
    tau = res.tau(np.linspace(0, T, 97))[:, 0]
    assert np.max(np.abs(np.abs(tau).max() - a)) < 0.02 * a  # its amplitude is that of the sinusoid


def test_power_bound_holds():
    res = ocp.optimize_flagellum(FIL, period=T, torque_bound=A, K=8, power_bound=1.0)
    assert res.success, res.message
    assert res.quantities["mean_power"] <= 1.0 + CONSTRAINT_TOL


def test_optimal_torque_replays_as_the_simulated_square_wave():
    # independent of collocation: CVODES on tau_1 = A sign(cos(omega t)), graded Gauss quadrature of the means.
    # Without the phase condition the NLP (K divisible by 4) is free to switch on mesh points, at T/4 and 3T/4,
    # so its replay is that square wave up to the rounding of |U| to A (IPOPT tol 1e-8).
    square = ocp.sinusoid_performance(FIL, period=T, amplitude=A, waveform="square")
    res = ocp.optimize_flagellum(FIL, period=T, torque_bound=A, K=16, phase_condition=False)
    assert res.success, res.message
    rep = res.resimulate()
    assert rep.quantities["thrust"] == pytest.approx(square["thrust"], rel=2e-3)
    assert rep.quantities["mean_power"] == pytest.approx(square["mean_power"], rel=2e-3)


def test_sinusoid_thrust_matches_the_propulsion_module():
    # a second implementation (nlink_casadi.propulsion: linear-theory start, its own period averaging): the mean
    # base reaction along the mean axis (+x there) is minus our thrust; both from CVODES at tight tolerances
    a = 0.3
    ours = ocp.sinusoid_performance(FIL, period=T, amplitude=a)
    theirs = nc.driven_mean_thrust(FIL, amplitude=a, omega=2 * math.pi / T)
    assert ours["thrust"] > 0
    assert ours["thrust"] == pytest.approx(-theirs.force[0], rel=1e-4)


def test_joint_moments_add_thrust():
    # controlling tau_2..tau_N as well is a superset of the base-torque problem (same mesh), so it cannot do worse
    base = ocp.optimize_flagellum(FIL, period=T, torque_bound=A, K=8)
    joints = ocp.optimize_flagellum(FIL, period=T, torque_bound=A, K=8, joint_torque_bound=0.5 * A)
    assert base.success and joints.success, joints.message
    assert joints.U.shape[-1] == N
    assert np.max(np.abs(joints.U[..., 1:])) <= 0.5 * A * (1 + 1e-7)
    assert joints.quantities["thrust"] >= base.quantities["thrust"] * (1 - 1e-6)


def test_sinusoid_power_by_parts_equals_the_power_with_the_models_rate():
    # sinusoid_performance integrates the mean power by parts, mean(theta_1 dtau_1/dt), from the base angle
    # alone; the mean of the power with the model's rate (-w_1 tau_1, nlink_casadi's Trajectory.power) is the same
    # number on the periodic motion.  Independent here: an own CVODES run at tight tolerances, the trapezoid rule
    # on the model's power.  N = 10: its rate is still well conditioned (the two differed by 1.3e-5 at N = 160
    # at the reference's tolerances, where the by-parts value was the one that did not move with them).
    fil = nc.Filament(10, base="pinned")
    period = 2 * math.pi / fil.omega_for_sperm_number(SP)
    amp = 0.5
    ref = ocp.sinusoid_performance(fil, period=period, amplitude=amp)
    n_t = ocp.transient_periods(fil, period)
    grid = np.concatenate([np.linspace(0.0, n_t * period, 4 * n_t + 1)[:-1], n_t * period
                           + np.linspace(0.0, period, 129)])
    traj = nc.simulate(fil, np.zeros(10), grid, rtol=1e-11, atol=1e-13, actuated=True,
                       drive=ocp.sinusoid_drive(fil, amplitude=amp, period=period))
    power = traj.power()[4 * n_t:][:-1].mean()
    assert ref["mean_power"] == pytest.approx(power, rel=1e-8)
