"""Twin test: the turning shortcut's reduced replay (``replay_turn``: momenta, heading and arc
length only, with the drag written through |V|) equals the full planar body replay
(``replay_3d``: the compiled ``body_rhs`` of eqs 23-31 over the same forcing table) to 1e-12."""
import numpy as np
import pytest

from labriform.engine.fast import layout as K
from labriform.engine.fast import table
from labriform.engine.fast.step import new_work
from labriform.engine.fast.turning import replay_3d, replay_turn
from labriform.params import Gait, ModelOptions, paper_fish


@pytest.mark.parametrize("seed", range(4))
def test_reduced_turning_replay_is_the_full_body_replay(seed):
    rng = np.random.default_rng(seed)
    P, _ = table.design_table({"freq": np.array([rng.uniform(0.5, 3.0)])}, 1,
                              fish=paper_fish("JF1"), gait=Gait(), options=ModelOptions(),
                              experiment="turn")
    prm = P[0]
    ns = 40
    tab = np.zeros((ns, K.N_TAB))
    tab[:, 0] = rng.uniform(0.002, 0.01, ns)                  # step h [s]
    tab[:, 1:] = rng.normal(0.0, 1e-3, (ns, K.N_TAB - 1))    # forcing channels (N, N m, momenta)
    Y = np.zeros(K.N_BODY)
    Y[[K.B_PX, K.B_PY, K.B_H]] = rng.normal(0.0, [5e-3, 2e-3, 1e-5])
    x = Y[[K.B_PX, K.B_PY, K.B_H]].copy()
    replay_3d(Y, tab, ns, prm, new_work(2))
    J, Ds, A, G = np.zeros((3, 3)), np.zeros((4, 3, 3)), np.zeros((3, 3)), np.zeros((2, 3))
    dpsi, arc = replay_turn(x, tab, ns, prm, False, J, Ds, A, G)
    np.testing.assert_allclose(x, Y[[K.B_PX, K.B_PY, K.B_H]], rtol=1e-12, atol=0)
    assert dpsi == pytest.approx(Y[K.B_PSI], rel=1e-12)
    assert arc == pytest.approx(Y[K.B_ARC], rel=1e-12)


def test_tangent_linear_jacobian_is_the_derivative_of_the_replay():
    rng = np.random.default_rng(7)
    P, _ = table.design_table({"freq": np.array([1.5])}, 1, fish=paper_fish("JF1"), gait=Gait(),
                              options=ModelOptions(), experiment="turn")
    prm, ns = P[0], 30
    tab = np.zeros((ns, K.N_TAB))
    tab[:, 0] = 0.005
    tab[:, 1:] = rng.normal(0.0, 1e-3, (ns, K.N_TAB - 1))
    x0 = np.array([4e-3, 1e-3, 5e-6])
    J, Ds, A, G = np.zeros((3, 3)), np.zeros((4, 3, 3)), np.zeros((3, 3)), np.zeros((2, 3))
    x = x0.copy()
    replay_turn(x, tab, ns, prm, True, J, Ds, A, G)
    fd = np.zeros((3, 3))
    fdg = np.zeros((2, 3))
    for b in range(3):
        e = np.zeros(3)
        e[b] = 1e-6 * abs(x0[b])
        xp, xm = x0 + e, x0 - e
        gp = replay_turn(xp, tab, ns, prm, False, np.zeros((3, 3)), Ds, A, np.zeros((2, 3)))
        gm = replay_turn(xm, tab, ns, prm, False, np.zeros((3, 3)), Ds, A, np.zeros((2, 3)))
        fd[:, b] = (xp - xm) / (2 * e[b])
        fdg[:, b] = (np.array(gp) - np.array(gm)) / (2 * e[b])
    np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-9)
    # the derivatives of the cycle's heading change and arc (the linearised window's)
    np.testing.assert_allclose(G, fdg, rtol=1e-5, atol=1e-9 * np.abs(fdg).max())
