"""Lab controllers: each a small module with the same interface (see base.py)."""

from __future__ import annotations

from collections.abc import Callable

from megafc.lab.controllers.base import Controller, ThrustModel
from megafc.lab.controllers.flc import Flc
from megafc.lab.controllers.ibs import Ibs
from megafc.lab.controllers.lqr import Lqg, Lqr
from megafc.lab.controllers.mpc import Mpc
from megafc.lab.controllers.pid import Pid
from megafc.lab.controllers.rbfnn import Rbfnn
from megafc.lab.controllers.se3 import Se3

FACTORIES: dict[str, Callable[[ThrustModel], Controller]] = {
    "pid": Pid,
    "ibs": Ibs,
    "lqr": Lqr,
    "lqg": Lqg,
    "mpc": Mpc,
    "flc": Flc,
    "rbfnn": Rbfnn,
    "se3": Se3,
}
NAMES = tuple(FACTORIES)


MPC_SOLVERS = ("osqp", "numpy")


def build(name: str, model: ThrustModel, mpc_solver: str = "osqp") -> Controller:
    if name == "mpc":
        return Mpc(model, solver=mpc_solver)
    try:
        return FACTORIES[name](model)
    except KeyError:
        raise ValueError(f"unknown controller {name!r} (one of {', '.join(NAMES)})") from None
