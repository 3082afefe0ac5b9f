"""The N-link filament as symbolic CasADi data.

This module knows nothing about integrators or optimisers: it builds CasADi
Functions of the reduced state ``X`` (and of the actuation inputs) that
:func:`nlink_casadi.simulate` and the optimal-control package consume.

Notation follows the paper (``../shared/papers``): links of length h = L/N,
angles theta_i, tangents e_i = (cos theta_i, sin theta_i), normals
e_i,perp = (-sin theta_i, cos theta_i), contact forces n_1..n_{N+1} and
moments m_1..m_{N+1} (n_i, m_i exerted by link i on link i-1, or on the wall
for i = 1), drag matrices C(theta) of eq. ``C``.

Sign convention for actuation (the one place it is defined)
-----------------------------------------------------------
The active moment ``tau_i`` is *added* to the contact moment at joint i:

* joints 2..N: ``m_i = (E/h) (theta_i - theta_{i-1}) + tau_i``;
* pinned base: ``m_1 = tau_1`` (the base motor torque);
* clamped base, ``clamp="joint"``: ``m_1 = (2E/h) (theta_1 - alpha) + tau_1``;
* free base and welded clamp: ``tau_1`` has no effect (``m_1 = 0``, or the
  clamp reaction).

A positive ``tau_i`` acts like a bending moment that turns link i clockwise
relative to link i-1 (a preferred curvature ``kappa_i`` corresponds to
``tau_i = -E kappa_i``).  For the welded clamp the base angle is
``theta_1 = alpha`` with rate ``alpha_dot``; for a passive welded clamp both
are constants (``alpha = theta_1(0)``, ``alpha_dot = 0``).

Formulations
------------
``block`` and ``schur`` are the paper's dense systems (eqs. ``matrixAXF`` and
``definition B``), for inspection and verification: O(N^2) entries.

``rhs`` is solved in local unknowns: midpoint velocities u_i = rdot_{i+1/2},
angular velocities omega_i and contact forces n_j as Lagrange multipliers of
the joint constraints rdot_j(link j-1) = rdot_j(link j).  Eliminating the
block-diagonal dissipation leaves the symmetric positive definite,
block-tridiagonal system ``S lambda = b`` (2x2 blocks) for the contact forces,
solved by a sparse LDL^T factorisation: O(N) per evaluation.  The Jacobian of
``rhs`` is the implicit-function-theorem derivative
``dXdot/dX = d_X Xdot + d_lambda Xdot  S^{-1} d_X (b - S lambda)``, whose three
sparse inner Jacobians come from CasADi's AD; it is attached to ``rhs`` as its
custom Jacobian, so CVODES's Newton matrix costs O(N^2) per evaluation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .filament import Filament

__all__ = ["FilamentModel", "ModelFunction", "build_model"]

_LINSOL = "ldl"  # sparse LDL^T: S is symmetric positive definite, and ldl generates C code


class ModelFunction:
    """A CasADi Function with named inputs whose optional inputs have defaults.

    Calling it with numeric arguments returns numpy arrays; calling it with
    CasADi symbols returns CasADi expressions.  The raw Function is
    :attr:`function`.

    Parameters
    ----------
    function : casadi.Function
        First input is the state ``X``.
    defaults : dict
        Default numeric value of each further input.
    """

    def __init__(self, function: ca.Function, defaults: dict):
        self.function = function
        self.defaults = dict(defaults)
        self.name = function.name()
        self.input_names = tuple(function.name_in())
        self.output_names = tuple(function.name_out())

    def _args(self, X, inputs):
        unknown = set(inputs) - set(self.input_names[1:])
        if unknown:
            raise TypeError(
                f"{self.name}() got unexpected input(s) {sorted(unknown)}; "
                f"its inputs are {list(self.input_names)}"
            )
        args = [X]
        for name in self.input_names[1:]:
            value = inputs.get(name)
            args.append(self.defaults[name] if value is None else value)
        return args

    def __call__(self, X, **inputs):
        args = self._args(X, inputs)
        symbolic = any(isinstance(a, (ca.SX, ca.MX)) for a in args)
        if not symbolic:
            for name, a in zip(self.input_names, args):
                n_expected = self.function.size1_in(self.input_names.index(name))
                size = np.size(a)
                if size != n_expected:
                    raise ValueError(
                        f"{self.name}(): input {name!r} must have {n_expected} entries, got shape {np.shape(a)}"
                    )
        out = self.function(*args)
        if not isinstance(out, (list, tuple)):
            out = [out]
        if not symbolic:
            out = [np.array(o, dtype=float) for o in out]
            out = [o.ravel() if o.shape[1] == 1 else o for o in out]
        return out[0] if len(out) == 1 else tuple(out)

    def __repr__(self):
        return f"ModelFunction({self.function!r})"


@dataclass(frozen=True)
class _Inputs:
    """Symbols of one model: state and the further inputs."""

    X: ca.SX
    alpha: ca.SX | None
    alpha_dot: ca.SX | None
    tau: ca.SX | None

    @property
    def extra(self):
        return [(n, s) for n, s in (("alpha", self.alpha), ("alpha_dot", self.alpha_dot), ("tau", self.tau))
                if s is not None]

    @property
    def all(self):
        return [self.X] + [s for _, s in self.extra]

    @property
    def names(self):
        return ["X"] + [n for n, _ in self.extra]


def _make_inputs(fil: Filament, actuated: bool) -> _Inputs:
    X = ca.SX.sym("X", fil.n_state)
    alpha = ca.SX.sym("alpha") if fil.base == "clamped" else None
    alpha_dot = ca.SX.sym("alpha_dot") if fil.welded else None
    tau = ca.SX.sym("tau", fil.N) if actuated else None
    return _Inputs(X, alpha, alpha_dot, tau)


class _Kinematics:
    """Angles, frames and moments of the links as SX expressions."""

    def __init__(self, fil: Filament, inp: _Inputs):
        N, h, E = fil.N, fil.h, fil.E
        self.fil = fil
        X = inp.X
        if fil.base == "free":
            theta = X[:N]
        elif fil.welded:
            theta = ca.vertcat(inp.alpha, X)
        else:
            theta = X
        self.theta = theta
        self.cos = ca.cos(theta)
        self.sin = ca.sin(theta)
        self.e = [ca.vertcat(self.cos[i], self.sin[i]) for i in range(N)]
        self.p = [ca.vertcat(-self.sin[i], self.cos[i]) for i in range(N)]
        tau = inp.tau if inp.tau is not None else ca.SX.zeros(N)
        m = [ca.SX(0)] * (N + 1)  # m[0] = m_1 ... m[N] = m_{N+1} = 0
        for i in range(1, N):
            m[i] = E / h * (theta[i] - theta[i - 1]) + tau[i]
        if fil.base == "pinned":
            m[0] = tau[0]
        elif fil.base == "clamped" and not fil.welded:
            m[0] = 2 * E / h * (theta[0] - inp.alpha) + tau[0]
        self.m = m  # for the welded clamp m[0] is the unknown reaction, filled in later
        # known angular velocity of link 1 for the welded clamp
        self.omega1 = inp.alpha_dot if fil.welded else None
        self.unknown_omega = [not (fil.welded and i == 0) for i in range(N)]

    def drag(self, i):
        """Drag matrix C(theta_i) of eq. ``C`` (2x2, negative definite)."""
        f = self.fil
        e = self.e[i]
        return -(f.c_perp * ca.SX.eye(2) + (f.c_par - f.c_perp) * (e @ e.T))

    def drag_inverse_resistance(self, i):
        """(-h C(theta_i))^{-1}: mobility of link i's midpoint (2x2)."""
        f = self.fil
        e = self.e[i]
        return (ca.SX.eye(2) / f.c_perp + (1 / f.c_par - 1 / f.c_perp) * (e @ e.T)) / f.h


def _local_system(fil: Filament, inp: _Inputs):
    """Sparse system in local unknowns (see module docstring).

    Returns
    -------
    S : SX, (n_lam, n_lam) sparse block tridiagonal
    b : SX, (n_lam, 1)
    post : callable lambda -> dict with omega, u, xdot, forces, moments
    """
    N, h = fil.N, fil.h
    kin = _Kinematics(fil, inp)
    p, m = kin.p, kin.m
    Hw = 12.0 / (h**3 * fil.c_perp)  # inverse rotational resistance of a link
    rot = 3.0 / (h * fil.c_perp)  # (h/2)^2 * Hw
    mob = [kin.drag_inverse_resistance(i) for i in range(N)]
    g = [m[i + 1] - m[i] for i in range(N)]  # torque load on link i (unused for welded link 1)
    first = 1 if fil.base == "free" else 0  # constraint j (0-based joint index): joints first..N-1
    joints = list(range(first, N))
    n_c = len(joints)
    rows, cols, vals, rhs = [], [], [], []

    def add(bi, bj, block):
        for a in range(2):
            for c in range(2):
                rows.append(2 * bi + a)
                cols.append(2 * bj + c)
                vals.append(block[a, c])

    for k, j in enumerate(joints):
        # constraint at joint j (0-based; joint j is the start of link j):
        #   u_j - u_{j-1} - (h/2)(omega_{j-1} p_{j-1} + omega_j p_j) = 0   (j >= 1)
        #   u_0 - (h/2) omega_0 p_0 = 0                                    (j = 0, fixed base)
        D = mob[j]
        b_j = ca.SX.zeros(2)
        if kin.unknown_omega[j]:
            D = D + rot * (p[j] @ p[j].T)
            b_j -= (h / 2) * Hw * g[j] * p[j]
        if j >= 1:
            D = D + mob[j - 1]
            if kin.unknown_omega[j - 1]:
                D = D + rot * (p[j - 1] @ p[j - 1].T)
                b_j -= (h / 2) * Hw * g[j - 1] * p[j - 1]
        if fil.welded and j in (0, 1):
            b_j -= (h / 2) * kin.omega1 * p[0]
        add(k, k, D)
        if k + 1 < n_c:
            off = -mob[j]
            if kin.unknown_omega[j]:
                off = off + rot * (p[j] @ p[j].T)
            add(k, k + 1, off)
            add(k + 1, k, off.T)
        rhs.append(b_j)
    S = ca.SX.triplet(rows, cols, ca.vertcat(*vals), 2 * n_c, 2 * n_c) if n_c else ca.SX(0, 0)
    b = ca.vertcat(*rhs) if n_c else ca.SX(0, 1)

    def post(lam):
        zero = ca.SX.zeros(2)
        n = [zero] * (N + 1)
        for k, j in enumerate(joints):
            n[j] = lam[2 * k:2 * k + 2]
        omega = []
        for i in range(N):
            if kin.unknown_omega[i]:
                omega.append(Hw * (g[i] + (h / 2) * ca.dot(p[i], n[i] + n[i + 1])))
            else:
                omega.append(kin.omega1)
        u = [mob[i] @ (n[i + 1] - n[i]) for i in range(N)]
        moments = list(m)
        if fil.welded:
            moments[0] = m[1] + (h / 2) * ca.dot(p[0], n[0] + n[1]) - h**3 / 12 * fil.c_perp * kin.omega1
        if fil.base == "free":
            r1dot = u[0] - (h / 2) * omega[0] * p[0]
            xdot = ca.vertcat(*omega, r1dot)
        elif fil.welded:
            xdot = ca.vertcat(*omega[1:])
        else:
            xdot = ca.vertcat(*omega)
        return dict(
            xdot=xdot,
            omega=ca.vertcat(*omega),
            u=ca.horzcat(*u).T,
            forces=ca.horzcat(*n).T,
            moments=ca.vertcat(*moments),
        )

    return kin, S, b, post


def _dense_block(fil: Filament, inp: _Inputs):
    """The block system of eq. ``matrixAXF`` as dense SX (A, F).

    Unknowns are ordered (n_1..n_N, Xdot, m_1..m_N).  Rows: force balance
    (2N), moment balance (N), for a free base the two rows n_1 = 0, then the
    constitutive rows (N; N-1 for the welded clamp, whose m_1 is a reaction).
    """
    N, h = fil.N, fil.h
    kin = _Kinematics(fil, inp)
    nx = fil.n_state
    size = fil.block_size
    A = ca.SX.zeros(size, size)
    F = ca.SX.zeros(size, 1)
    col_n, col_x, col_m = 0, 2 * N, 2 * N + nx
    # G: rdot_{i+1/2} = (G Xdot)_i + known part (welded clamp: alpha_dot)
    G = ca.SX.zeros(2 * N, nx)
    known = ca.SX.zeros(2 * N, 1)
    theta_col = {i: (i if fil.base != "clamped" or not fil.welded else i - 1) for i in range(N)}
    for i in range(N):
        if fil.base == "free":
            G[2 * i:2 * i + 2, N:N + 2] = ca.SX.eye(2)
        for k in range(i + 1):
            w = h if k < i else h / 2
            if kin.unknown_omega[k]:
                G[2 * i:2 * i + 2, theta_col[k]] = w * kin.p[k]
            else:
                known[2 * i:2 * i + 2] += w * kin.omega1 * kin.p[k]
    # force balance rows: n_{i+1} - n_i + h C_i rdot_{i+1/2} = 0
    for i in range(N):
        r = 2 * i
        A[r:r + 2, col_n + 2 * i:col_n + 2 * i + 2] = -ca.SX.eye(2)
        if i + 1 < N:
            A[r:r + 2, col_n + 2 * i + 2:col_n + 2 * i + 4] = ca.SX.eye(2)
        Ci = kin.drag(i)
        A[r:r + 2, col_x:col_x + nx] = h * Ci @ G[r:r + 2, :]
        F[r:r + 2] = -h * Ci @ known[r:r + 2]
    # moment balance rows: m_{i+1} - m_i + (h/2) p_i.(n_i + n_{i+1}) - h^3/12 c_perp thetadot_i = 0
    r0 = 2 * N
    for i in range(N):
        r = r0 + i
        A[r, col_n + 2 * i:col_n + 2 * i + 2] = (h / 2) * kin.p[i].T
        if i + 1 < N:
            A[r, col_n + 2 * i + 2:col_n + 2 * i + 4] = (h / 2) * kin.p[i].T
        if kin.unknown_omega[i]:
            A[r, col_x + theta_col[i]] = -h**3 / 12 * fil.c_perp
        else:
            F[r] = h**3 / 12 * fil.c_perp * kin.omega1
        A[r, col_m + i] = -1
        if i + 1 < N:
            A[r, col_m + i + 1] = 1
    r = r0 + N
    if fil.base == "free":
        A[r:r + 2, col_n:col_n + 2] = ca.SX.eye(2)
        r += 2
    # constitutive rows
    for i in range(N):
        if fil.welded and i == 0:
            continue
        A[r, col_m + i] = 1
        F[r] = kin.m[i]
        r += 1
    return A, F


def _schur(fil: Filament, A, F):
    """Exact Schur complement B Xdot = Ftilde of the block system (eq. ``definition B``).

    A11 is block bidiagonal with -I on the diagonal and I above it, so
    A11^{-1} y is the reverse running sum n_i = -sum_{k >= i} y_k.
    """
    N = fil.N
    nx = fil.n_state
    n2 = 2 * N
    A12 = A[:n2, n2:n2 + nx]
    F1 = F[:n2]

    def a11_solve(Y):
        out = [None] * N
        acc = ca.SX.zeros(2, Y.shape[1])
        for i in range(N - 1, -1, -1):
            acc = acc + Y[2 * i:2 * i + 2, :]
            out[i] = -acc
        return ca.vertcat(*out)

    P = a11_solve(A12)
    q = a11_solve(F1)
    n_rows = N + (2 if fil.base == "free" else 0)
    rows = list(range(n2, n2 + n_rows))
    if fil.welded:
        rows = rows[1:]  # link 1's moment balance only determines the reaction m_1
    A21 = A[rows, :n2]
    A22 = A[rows, n2:n2 + nx]
    A23 = A[rows, n2 + nx:]
    M = ca.SX.zeros(N, 1)  # constitutive values; the welded m_1 never enters the kept rows
    # constitutive values: m for each M-column, read from the kinematics through F
    const_rows = list(range(n2 + N + (2 if fil.base == "free" else 0), A.shape[0]))
    first_m = 1 if fil.welded else 0
    for k, r in enumerate(const_rows):
        M[first_m + k] = F[r]
    B = A22 - A21 @ P
    Ft = F[rows] - A23 @ M - A21 @ q
    return B, Ft


@dataclass(eq=False)
class FilamentModel:
    """Symbolic CasADi model of an N-link filament (built by :func:`build_model`).

    Attributes
    ----------
    filament : Filament
    actuated : bool
        Whether the Functions take the active moments ``tau`` (shape (N,)).
    input_names : tuple of str
        Inputs of every model Function, state first: ``("X",)`` plus
        ``"alpha"`` (clamped base angle), ``"alpha_dot"`` (welded clamp
        rate) and ``"tau"`` as they apply.
    defaults : dict
        Default value of each input after ``X`` (zeros).

    Notes
    -----
    Functions are built on first access and kept:

    * :attr:`rhs` X -> Xdot, shape (n_state,);
    * :attr:`rhs_jac` X -> dXdot/dX, shape (n_state, n_state), by AD;
    * :attr:`outputs` X -> (Xdot, forces (N+1, 2), moments (N+1,));
    * :attr:`block` X -> (A, F), eq. ``matrixAXF`` (dense);
    * :attr:`schur` X -> (B, Ftilde), eq. ``definition B`` (dense).
    """

    filament: Filament
    actuated: bool = False
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        fil = self.filament
        self._inputs = _make_inputs(fil, self.actuated)
        self.input_names = tuple(self._inputs.names)
        self.defaults = {n: np.zeros(s.numel()) for n, s in self._inputs.extra}

    @property
    def n_state(self) -> int:
        """Size of the reduced state X."""
        return self.filament.n_state

    @property
    def state_names(self) -> tuple:
        """Names of the entries of X."""
        f = self.filament
        first = 2 if f.welded else 1
        names = [f"theta_{i}" for i in range(first, f.N + 1)]
        if f.base == "free":
            names += ["r1_x", "r1_y"]
        return tuple(names)

    def symbols(self):
        """Fresh MX symbols for every input, in :attr:`input_names` order."""
        return [ca.MX.sym(n, s.sparsity()) for n, s in zip(self.input_names, self._inputs.all)]

    def _get(self, key, builder):
        if key not in self._cache:
            self._cache[key] = builder()
        return self._cache[key]

    # -- fast local formulation -------------------------------------------------
    def _local(self):
        def build():
            inp = self._inputs
            kin, S, b, post = _local_system(self.filament, inp)
            lam = ca.SX.sym("lam", b.shape[0])
            out = post(lam)
            names = inp.names
            # ca.cse merges the repeated subexpressions of the link loops (e.g. p_j p_j^T in a diagonal and an
            # off-diagonal block): 27% fewer SX instructions in filament_S
            fS = ca.Function("filament_S", inp.all, ca.cse([S, b]), names, ["S", "b"])
            fpost = ca.Function(
                "filament_post", inp.all + [lam], ca.cse([out["xdot"], out["forces"], out["moments"]]),
                names + ["lam"], ["xdot", "forces", "moments"],
            )
            allin = ca.vertcat(*[ca.vec(s) for s in inp.all])
            res = b - S @ lam
            fjac = ca.Function(
                "filament_jac_parts", inp.all + [lam],
                ca.cse([ca.jacobian(res, allin), ca.jacobian(out["xdot"], allin), ca.jacobian(out["xdot"], lam)]),
                names + ["lam"], ["res_in", "xdot_in", "xdot_lam"],
            )
            return fS, fpost, fjac
        return self._get("local", build)

    @property
    def implicit(self) -> ca.Function:
        """Implicit form of the dynamics, for direct collocation: (inputs, lam) -> (residual, xdot, forces, moments).

        ``residual = b(X, inputs) - S(X) lam`` (shape (n_lam,)) vanishes exactly when ``lam`` are the contact
        forces of the local formulation (module docstring); then ``xdot`` (n_state,), ``forces`` (N+1, 2) and
        ``moments`` (N+1,) are those of :attr:`outputs`.  A pure SX Function (no linear solve), so it can be
        expanded inside an NLP.  ``n_lam = fn.size1_in(fn.n_in() - 1)``.
        """
        def build():
            fS, fpost, _ = self._local()
            inp = self._inputs
            lam = ca.SX.sym("lam", fS.size1_out(1))
            S, b = fS(*inp.all)
            xdot, forces, moments = fpost(*inp.all, lam)
            return ca.Function("filament_implicit", inp.all + [lam], [b - S @ lam, xdot, forces, moments],
                               inp.names + ["lam"], ["residual", "xdot", "forces", "moments"])
        return self._get("implicit", build)

    def _solve_lambda(self, fS, args):
        S, b = fS(*args)
        if b.shape[0] == 0:
            return S, ca.MX(0, 1)
        return S, ca.solve(S, b, _LINSOL)

    @property
    def rhs(self) -> ModelFunction:
        """X -> Xdot (n_state,), solved in O(N); carries its exact AD Jacobian."""
        def build():
            fS, fpost, fjac = self._local()
            args = self.symbols()
            S, lam = self._solve_lambda(fS, args)
            xdot = fpost(*args, lam)[0]
            # implicit-function-theorem Jacobian w.r.t. every input
            res_in, xdot_in, xdot_lam = fjac(*args, lam)
            if lam.shape[0] and res_in.shape[1] > 1.25 * xdot_lam.shape[0]:
                # many inputs (active moments tau: N more columns than X): solve for the n_state rows of
                # xdot_lam S^{-1} instead of the columns of S^{-1} res_in (S is symmetric); measured 2x
                # cheaper for an actuated model at N = 160-320, and 10-15% dearer for a passive one
                J = xdot_in + ca.mtimes(ca.solve(S, ca.densify(xdot_lam.T), _LINSOL).T, res_in)
            elif lam.shape[0]:
                J = xdot_in + ca.mtimes(xdot_lam, ca.solve(S, ca.densify(res_in), _LINSOL))
            else:
                J = xdot_in
            out_sym = ca.MX.sym("out_xdot", xdot.sparsity())
            blocks, offset = [], 0
            for a in args:
                n = a.numel()
                blocks.append(J[:, offset:offset + n])
                offset += n
            jac = ca.Function(
                "jac_filament_rhs", args + [out_sym], blocks,
                list(self.input_names) + ["out_xdot"], [f"jac_xdot_{n}" for n in self.input_names],
            )
            fn = ca.Function(
                "filament_rhs", args, [xdot], list(self.input_names), ["xdot"],
                {"custom_jacobian": jac, "jac_penalty": 0, "never_inline": True},
            )
            return ModelFunction(fn, self.defaults)
        return self._get("rhs", build)

    @property
    def rhs_jac(self) -> ModelFunction:
        """X -> dXdot/dX, shape (n_state, n_state), by CasADi AD (implicit differentiation)."""
        def build():
            args = self.symbols()
            J = ca.jacobian(self.rhs.function(*args), args[0])
            fn = ca.Function("filament_rhs_jac", args, [J], list(self.input_names), ["dxdot_dX"])
            return ModelFunction(fn, self.defaults)
        return self._get("rhs_jac", build)

    @property
    def outputs(self) -> ModelFunction:
        """X -> (Xdot (n_state,), forces n_1..n_{N+1} (N+1, 2), moments m_1..m_{N+1} (N+1,))."""
        def build():
            fS, fpost, _ = self._local()
            args = self.symbols()
            _, lam = self._solve_lambda(fS, args)
            xdot, forces, moments = fpost(*args, lam)
            fn = ca.Function("filament_outputs", args, [xdot, forces, moments], list(self.input_names),
                             ["xdot", "forces", "moments"])
            return ModelFunction(fn, self.defaults)
        return self._get("outputs", build)

    # -- the paper's dense systems ------------------------------------------------
    @property
    def block(self) -> ModelFunction:
        """X -> (A, F): the block system of eq. ``matrixAXF``, unknowns (n_1..n_N, Xdot, m_1..m_N)."""
        def build():
            inp = self._inputs
            A, F = _dense_block(self.filament, inp)
            fn = ca.Function("filament_block", inp.all, [A, F], inp.names, ["A", "F"])
            return ModelFunction(fn, self.defaults)
        return self._get("block", build)

    @property
    def schur(self) -> ModelFunction:
        """X -> (B, Ftilde): the exact Schur complement B Xdot = Ftilde (eq. ``definition B``).

        B = A22 - A21 A11^{-1} A12 equals minus the dissipation matrix M(X) of
        eq. ``matrix_energy``: symmetric negative definite.
        """
        def build():
            inp = self._inputs
            A, F = _dense_block(self.filament, inp)
            B, Ft = _schur(self.filament, A, F)
            fn = ca.Function("filament_schur", inp.all, [B, Ft], inp.names, ["B", "Ftilde"])
            return ModelFunction(fn, self.defaults)
        return self._get("schur", build)


@functools.lru_cache(maxsize=64)
def _build_cached(filament: Filament, actuated: bool) -> FilamentModel:
    return FilamentModel(filament, actuated)


def build_model(filament: Filament, *, actuated: bool = False) -> FilamentModel:
    """Build (or fetch from the cache) the symbolic model of a filament.

    Parameters
    ----------
    filament : Filament
    actuated : bool, default False
        Give every Function the input ``tau`` of N active moments (see the
        sign convention in :mod:`nlink_casadi.model`).  A passive model has no
        such input.

    Returns
    -------
    FilamentModel
        Repeated calls with an equal filament return the same object.
    """
    if not isinstance(filament, Filament):
        raise TypeError(f"filament must be a nlink_casadi.Filament, got {type(filament).__name__}")
    return _build_cached(filament, bool(actuated))
