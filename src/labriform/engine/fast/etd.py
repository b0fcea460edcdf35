"""The exponential integrator's coefficients: ETDRK4 for the feathering equation.

The feathering equation (eq 17, DESIGN §3 item 5) is split into its linear part and the
hydrodynamic moment::

    d/dt (Lambda, Lambda_dot) = A (Lambda, Lambda_dot) + (0, m.M_hp / I_p),
    A = [[0, 1], [-K_S / I_p, -K_D / I_p]].

The linear part is integrated exactly by the exponential Runge-Kutta scheme ETDRK4 of Cox &
Matthews (2002, J. Comput. Phys. 176, 430), with ``phi``-functions of ``A h`` from one 5x5
matrix exponential (Al-Mohy & Higham's augmented matrix). The damper of a stiff joint (JF4 as
printed: ``I_p / K_D`` ~ 0.5 ms) then costs nothing in step size: the step is set by the
stroke, not by the joint. With ``A = 0`` ETDRK4 is the classical RK4. Order (measured by
``tests/engine/test_fast_order.py``): 4 on a smooth problem with a soft joint (JF1); with a stiff one
(JF4, ``h |lambda|`` of 5 to 40) the stiff order reduction of the Cox-Matthews scheme
(Hochbruck & Ostermann 2005) leaves slopes of 1.4 to 3.4.
"""

from __future__ import annotations

from .jit import kernel

__all__ = ["matmul", "expm", "etd_coefficients", "N_COEF", "EXPM_SCRATCH", "C_E", "C_EH",
           "C_PHI1H", "C_B1", "C_B23", "C_B4"]

#: layout of a coefficient vector (see :func:`etd_coefficients`): exp(A h) row-major, exp(A h/2)
#: row-major, phi1(A h/2) e2, and the three combinations of phi-functions of the final stage
C_E, C_EH, C_PHI1H, C_B1, C_B23, C_B4 = 0, 4, 8, 10, 12, 14
N_COEF = 16
#: shape of the matrix-exponential scratch of :func:`etd_coefficients`: five 5x5 blocks, at rows
#: X_ (scaled argument), E_ (the result), T_ (Taylor term), U_ (product), W_ (the argument)
EXPM_SCRATCH = (25, 5)
X_, E_, T_, U_, W_ = 0, 5, 10, 15, 20


@kernel(_nrt=False)
def matmul(A, B, n, C):
    """``C = A B`` for n x n matrices (C distinct from A and B)."""
    for i in range(n):
        for j in range(n):
            C[i, j] = 0.0
        for k in range(n):
            a = A[i, k]
            if a != 0.0:
                for j in range(n):
                    C[i, j] += a * B[k, j]


@kernel(_nrt=False)
def expm(W, n, work):
    """exp(W) of an n x n matrix (n <= 5) by scaling and squaring with a degree-14 Taylor
    polynomial; ``work`` is a (20, 5) scratch array; the result is left in
    ``work[E_:E_ + n, :n]``.
    """
    nrm = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += abs(W[i, j])
        nrm = max(nrm, s)
    sq = 0
    while nrm > 0.25:
        nrm *= 0.5
        sq += 1
    scale = 0.5 ** sq
    X = work[X_:X_ + n, :n]
    E = work[E_:E_ + n, :n]
    T = work[T_:T_ + n, :n]
    U = work[U_:U_ + n, :n]
    for i in range(n):
        for j in range(n):
            X[i, j] = W[i, j] * scale
            E[i, j] = 1.0 if i == j else 0.0
            T[i, j] = E[i, j]
    for k in range(1, 15):
        matmul(T, X, n, U)
        inv = 1.0 / k
        for i in range(n):
            for j in range(n):
                T[i, j] = U[i, j] * inv
                E[i, j] += T[i, j]
    for _ in range(sq):
        matmul(E, E, n, U)
        for i in range(n):
            for j in range(n):
                E[i, j] = U[i, j]


@kernel(_nrt=False)
def etd_coefficients(a21, a22, h, out, work):
    """ETDRK4 coefficients for ``A = [[0, 1], [a21, a22]]`` and step ``h`` into ``out[16]``.

    ``out[0:4]`` = exp(A h) (row-major), ``out[4:8]`` = exp(A h / 2), ``out[8:10]`` =
    ``phi1(A h/2) e2``, ``out[10:12]`` = ``(phi1 - 3 phi2 + 4 phi3)(A h) e2``, ``out[12:14]`` =
    ``(phi2 - 2 phi3)(A h) e2``, ``out[14:16]`` = ``(-phi2 + 4 phi3)(A h) e2``: the nonlinear
    term of the fin equation is ``(0, n)``, so only the phi-functions' second columns matter.
    The phi-functions come from one exponential of the augmented matrix
    ``[[A h, e2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0]]`` (Al-Mohy & Higham 2011).
    ``work`` is a (25, 5) scratch array.
    """
    W = work[W_:W_ + 5, :]
    for i in range(5):
        for j in range(5):
            W[i, j] = 0.0
    W[0, 1] = h
    W[1, 0] = a21 * h
    W[1, 1] = a22 * h
    W[1, 2] = 1.0
    W[2, 3] = 1.0
    W[3, 4] = 1.0
    expm(W, 5, work[0:W_, :])
    E = work[E_:E_ + 5, :]
    out[C_E + 0] = E[0, 0]
    out[C_E + 1] = E[0, 1]
    out[C_E + 2] = E[1, 0]
    out[C_E + 3] = E[1, 1]
    for r in range(2):
        p1, p2, p3 = E[r, 2], E[r, 3], E[r, 4]
        out[C_B1 + r] = p1 - 3.0 * p2 + 4.0 * p3
        out[C_B23 + r] = p2 - 2.0 * p3
        out[C_B4 + r] = -p2 + 4.0 * p3
    for i in range(5):
        for j in range(5):
            W[i, j] = 0.0
    W[0, 1] = 0.5 * h
    W[1, 0] = a21 * 0.5 * h
    W[1, 1] = a22 * 0.5 * h
    W[1, 2] = 1.0
    expm(W, 3, work[0:W_, :])
    E2 = work[E_:E_ + 3, 0:3]
    out[C_EH + 0] = E2[0, 0]
    out[C_EH + 1] = E2[0, 1]
    out[C_EH + 2] = E2[1, 0]
    out[C_EH + 3] = E2[1, 1]
    out[C_PHI1H + 0] = E2[0, 2]
    out[C_PHI1H + 1] = E2[1, 2]
