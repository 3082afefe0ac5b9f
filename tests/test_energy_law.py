"""Energy law with input, dE/dt + D = P, along actuated trajectories.

Integrated form: E(t_b) - E(t_a) = int_{t_a}^{t_b} (P - D) dt, with P = Trajectory.power() (derivation in its
docstring), D = Trajectory.dissipation(), E = Trajectory.energy(), the integral by composite 5-point
Gauss-Legendre quadrature on the output grid (the output times are the quadrature nodes).
"""

import numpy as np
import pytest

import nlink_casadi as nc
from nlink_casadi.actuation import base_angle_drive, base_torque, combine, travelling_wave

RTOL = 1e-9
_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)


def gauss_grid(t_a, t_b, n_sub):
    """Output grid 0, then on [t_a, t_b] the ends of n_sub equal subintervals and 5 Gauss nodes inside each.

    Returns the grid and the quadrature weights (zero at 0 and at the subinterval ends).  Starting the balance at
    t_a > 0 skips the initial layer (the drive switched on at t = 0 excites modes with rates ~ E N^4 / c_perp).
    """
    edges = np.linspace(t_a, t_b, n_sub + 1)
    t, w = [0.0, edges[0]], [0.0, 0.0]
    for a, b in zip(edges[:-1], edges[1:]):
        t += list(0.5 * (a + b) + 0.5 * (b - a) * _GL_X) + [b]
        w += list(0.5 * (b - a) * _GL_W) + [0.0]
    return np.array(t), np.array(w)


def energy_residual(traj, weights):
    """(|E(t_b) - E(t_a) - int (P - D)|, int (|P| + D)) over the whole trajectory."""
    E, P, D = traj.energy(), traj.power(), traj.dissipation()
    lhs = E[-1] - E[1]
    return abs(lhs - np.sum(weights * (P - D))), np.sum(weights * (np.abs(P) + D))


def _pinned():
    f = nc.Filament(12, base="pinned")
    w = f.omega_for_sperm_number(3.0)
    return f, dict(drive=base_torque(f, 0.5, w, phase=0.3)), 2 * np.pi / w


def _welded():
    f = nc.Filament(12, base="clamped", clamp="welded")
    w = f.omega_for_sperm_number(3.0)
    return f, dict(drive=base_angle_drive(f, 0.6, w, mean=0.2)), 2 * np.pi / w


def _joint():
    f = nc.Filament(12, base="clamped", clamp="joint")
    w = f.omega_for_sperm_number(3.0)
    # clamp drive plus a base torque and an internal wave: every term of P is exercised
    d = combine(base_angle_drive(f, 0.6, w, mean=0.2), base_torque(f, 0.2, 2 * w),
                travelling_wave(f, 1.0, 2 * np.pi, w))
    return f, dict(drive=d), 2 * np.pi / w


def _free_wave():
    f = nc.Filament(12, base="free")
    w = f.omega_for_sperm_number(4.0)
    return f, dict(drive=travelling_wave(f, 3.0, 2 * np.pi, w)), 2 * np.pi / w


@pytest.mark.parametrize("case", [_pinned, _welded, _joint, _free_wave], ids=["pinned", "welded", "joint", "free"])
def test_energy_balance_with_input(case):
    f, kw, period = case()
    t, weights = gauss_grid(0.5 * period, 1.5 * period, 12)
    traj = nc.simulate(f, np.zeros(f.N), t, rtol=RTOL, atol=1e-3 * RTOL, **kw)
    assert traj.success, traj.message
    residual, scale = energy_residual(traj, weights)
    # 5-point Gauss on 12 subintervals of a period (order 10, step T/12) integrates these smooth signals to
    # ~1e-12 relative, so the residual measures the integrator's global error on E, P, D, which is a small multiple
    # of rtol (measured 0.4..5 rtol for the four cases).  50 rtol keeps a 10x margin; a wrong term in P (sign,
    # missing alpha_dot m_1 or tau_1) is an O(1) relative error (next test).
    assert residual <= 50 * RTOL * scale, (residual, scale)
    # the input does real work over the interval (otherwise the test would be vacuous)
    assert np.sum(weights * np.abs(traj.power())) > 1e-3 * scale


def test_power_formula_catches_a_wrong_term():
    """Dropping the clamp-rate term -alpha_dot m_1 from P breaks the balance by O(1): the test above can fail."""
    f, kw, period = _welded()
    t, weights = gauss_grid(0.5 * period, 1.5 * period, 12)
    traj = nc.simulate(f, np.zeros(f.N), t, rtol=RTOL, atol=1e-3 * RTOL, **kw)
    wrong = traj.power() + traj.inputs()["alpha_dot"] * traj.moments()[:, 0]
    E, D = traj.energy(), traj.dissipation()
    residual = abs(E[-1] - E[1] - np.sum(weights * (wrong - D)))
    assert residual > 0.1 * np.sum(weights * (np.abs(wrong) + D))


@pytest.mark.parametrize("N, base", [(40, "free"), (160, "pinned")])
def test_power_identity_holds_at_any_state_at_large_N(N, base):
    # pointwise, without an integrator: P(X, tau) = grad E(X) . Xdot(X, tau) + D(X, tau) at a generic state, with
    # grad E by CasADi's differentiation of the energy output and the contact forces solved from the residual.
    # (Sampled along a CVODES run the mean of P is ill-conditioned at large N - see Trajectory.power - but the
    # identity itself is exact.)
    import casadi as ca

    fil = nc.Filament(N, base=base)
    fn = nc.build_model(fil, actuated=True).implicit
    rng = np.random.default_rng(1)
    X = np.concatenate([0.3 * np.sin(0.7 * np.arange(N)), np.zeros(fil.n_state - N)])
    X = X + 0.01 * rng.standard_normal(fil.n_state)
    tau = 0.5 * rng.standard_normal(N)
    Xs, taus = ca.SX.sym("X", fil.n_state), ca.SX.sym("tau", N)
    lam = ca.SX.sym("lam", fn.size1_in(fn.n_in() - 1))
    out = dict(zip(fn.name_out(), fn(Xs, taus, lam)))
    res = ca.Function("res", [Xs, taus, lam], [out["residual"], ca.jacobian(out["residual"], lam)])
    r0, J0 = res(X, tau, np.zeros(lam.numel()))
    lam_v = -np.linalg.solve(np.array(J0), np.array(r0).ravel())  # the residual is linear in lam
    f = ca.Function("f", [Xs, taus, lam], [out["xdot"], ca.gradient(out["energy"], Xs), out["dissipation"],
                                           out["power"]])
    xdot, grad_E, D, P = (np.array(v, dtype=float).ravel() for v in f(X, tau, lam_v))
    assert np.max(np.abs(np.array(res(X, tau, lam_v)[0]))) < 1e-8 * np.max(np.abs(np.array(r0)))
    assert grad_E @ xdot + D[0] == pytest.approx(P[0], rel=1e-12)


@pytest.mark.parametrize("N, base, head", [(7, "free", False), (7, "pinned", False), (7, "free", True),
                                           (40, "free", False)])
def test_dissipation_from_rates_is_the_models_dissipation(N, base, head):
    # nlink_casadi.mechanics.dissipation_from_rates rebuilds the link velocities from the state rates by
    # kinematics alone (joint velocities v_{i+1} = v_i + h w_i p_i); the model's dissipation takes them from the
    # contact forces through each link's mobility.  At the model's own rate both are the same number.
    import casadi as ca

    from nlink_casadi.mechanics import dissipation_from_rates

    kw = {"head": nc.Head(radius=0.1, drag_par=1.3, drag_perp=1.7, rotational_drag=0.05)} if head else {}
    fil = nc.Filament(N, base=base, **kw)
    fn = nc.build_model(fil, actuated=True).implicit
    rng = np.random.default_rng(2)
    X = np.concatenate([0.3 * np.sin(0.7 * np.arange(N)), np.zeros(fil.n_state - N)])
    X = X + 0.05 * rng.standard_normal(fil.n_state)
    tau = 0.5 * rng.standard_normal(N)
    Xs, taus, rates = ca.SX.sym("X", fil.n_state), ca.SX.sym("tau", N), ca.SX.sym("rates", fil.n_state)
    lam = ca.SX.sym("lam", fn.size1_in(fn.n_in() - 1))
    out = dict(zip(fn.name_out(), fn(Xs, taus, lam)))
    res = ca.Function("res", [Xs, taus, lam], [out["residual"], ca.jacobian(out["residual"], lam)])
    r0, J0 = res(X, tau, np.zeros(lam.numel()))
    lam_v = -np.linalg.solve(np.array(J0), np.array(r0).ravel())
    f = ca.Function("f", [Xs, taus, lam], [out["xdot"], out["dissipation"]])
    xdot, D = (np.array(v, dtype=float).ravel() for v in f(X, tau, lam_v))
    g = ca.Function("g", [Xs, rates], [dissipation_from_rates(fil, Xs, rates)])
    assert float(g(X, xdot)) == pytest.approx(D[0], rel=1e-12)
    # a quadratic form in the rates: another rate gives another value (the check can fail)
    assert float(g(X, 1.1 * xdot)) == pytest.approx(1.21 * D[0], rel=1e-12)
    with pytest.raises(ValueError, match="base"):
        dissipation_from_rates(nc.Filament(4, base="clamped"), ca.SX.sym("X", 4), ca.SX.sym("r", 4))
