"""The lab's MPC: its box-QP solver, its agreement with the LQR where no limit binds, OSQP, and
the command line without OSQP."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from megafc.lab.controllers.base import ThrustModel
from megafc.lab.controllers.lqr import Lqr
from megafc.lab.controllers.mpc import MpcCore, box_qp, have_osqp
from megafc.lab.trajectory import Ref
from megafc.plant import get_preset

Q = (3000.0, 1000.0, 30.0, 0.1)


def _random_qp(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    m = rng.normal(size=(n, n))
    return m @ m.T + 0.1 * np.eye(n), rng.normal(size=n) * 5


def test_box_qp_unconstrained_is_the_linear_solve() -> None:
    h, f = _random_qp(np.random.default_rng(1), 8)
    u = box_qp(h, f, np.full(8, -1e6), np.full(8, 1e6))
    assert u == pytest.approx(np.linalg.solve(h, -f), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_box_qp_meets_the_kkt_conditions(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 12
    h, f = _random_qp(rng, n)
    lo, hi = -np.abs(rng.normal(size=n)) * 0.3, np.abs(rng.normal(size=n)) * 0.3
    u = box_qp(h, f, lo, hi)
    g = h @ u + f
    assert np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12)
    free = (u > lo + 1e-9) & (u < hi - 1e-9)
    assert np.abs(g[free]).max(initial=0.0) < 1e-8
    assert np.all(g[np.isclose(u, lo)] >= -1e-8) and np.all(g[np.isclose(u, hi)] <= 1e-8)
    assert free.sum() < n  # the bounds did bind in this problem
    # no feasible point nearby has a lower cost
    cost = 0.5 * u @ h @ u + f @ u
    for _ in range(200):
        v = np.clip(u + rng.normal(size=n) * 0.05, lo, hi)
        assert 0.5 * v @ h @ v + f @ v >= cost - 1e-12


def test_mpc_first_move_is_the_lqr_where_no_limit_binds() -> None:
    lqr = Lqr(ThrustModel.of(get_preset("thesis")))
    core = MpcCore(100.0, lqr.tau, Q, 1.0, 20, "numpy")
    x = np.array([[0.01, 0.02, 0.0], [0.05, -0.03, 0.01], [0.1, 0.0, -0.1], [0.0, 0.2, 0.0]])
    u = core.move(x, np.full(3, -100.0), np.full(3, 100.0))
    assert u == pytest.approx(-(lqr.k * x).sum(axis=0), rel=1e-6)
    # a limit that binds: the move saturates where the LQR's would exceed it, in its direction
    big = core.move(x * 20, np.full(3, -3.0), np.full(3, 3.0))
    lin = -(lqr.k * x * 20).sum(axis=0)
    assert np.all(np.abs(big) <= 3.0 + 1e-9)
    assert np.all(np.sign(big) == np.sign(lin))


def test_mpc_limits_follow_the_tilt_and_thrust() -> None:
    from megafc.lab.controllers.mpc import Mpc

    m = ThrustModel.of(get_preset("thesis"))
    mpc = Mpc(m, solver="numpy")
    lo, hi = mpc.limits(Ref(np.zeros(3), np.zeros(3), np.zeros(3)))
    a_xy = m.gravity * np.tan(m.max_tilt)
    assert hi[0] == pytest.approx(a_xy) and lo[1] == pytest.approx(-a_xy)
    assert lo[2] < 0.0 < hi[2]  # up (negative z) and down both possible from hover


@pytest.mark.skipif(not have_osqp(), reason="OSQP not installed (pip install -e 'host[lab]')")
def test_osqp_and_the_builtin_solver_agree() -> None:
    tau = np.array([0.06, 0.06, 0.02])
    a = MpcCore(100.0, tau, Q, 1.0, 20, "osqp")
    b = MpcCore(100.0, tau, Q, 1.0, 20, "numpy")
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = rng.normal(size=(4, 3)) * 0.2
        lo, hi = -np.abs(rng.normal(size=3)) * 3, np.abs(rng.normal(size=3)) * 3
        assert a.move(x, lo, hi) == pytest.approx(b.move(x, lo, hi), abs=1e-4)


def test_cli_mpc_without_osqp_is_a_usage_error() -> None:
    code = ("import sys; sys.modules['osqp'] = None; from megafc.cli import main; "
            "sys.exit(main(['lab', '--controller', 'mpc', '--trajectory', 'hover']))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120, check=False)
    assert r.returncode == 2, r.stderr
    assert "OSQP" in r.stderr and "--mpc-solver numpy" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
