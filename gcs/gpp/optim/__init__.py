"""The GPP's single-objective optimizers (Tab. 5.7) behind one `Optimizer` protocol.

``make_optimizer(name, overrides)`` builds one by name: the thesis's ``aco_r``, ``pso``, ``ga``,
``igwo`` (Tab. 5.7 settings), the ``cmaes`` baseline, and ``pso_cma`` (PSO swarms then CMA-ES
refinement, built for issue 6's quality target: `gcs.gpp.optim.pso_cma`) and ``pso_pockets``
(a global PSO swarm, then one swarm per measurement-polygon pocket: `gcs.gpp.optim.pso_pockets`).
All are seeded
through the ``rng`` passed to ``minimize``.
"""

from __future__ import annotations

from typing import Any

from gcs.gpp.errors import GppError
from gcs.gpp.optim.aco_r import AcoR, AcoRSettings
from gcs.gpp.optim.base import Bounds, Objective, OptimResult, Optimizer, with_overrides
from gcs.gpp.optim.cmaes import CmaEs, CmaEsSettings
from gcs.gpp.optim.ga import Ga, GaSettings
from gcs.gpp.optim.igwo import IGwo, IGwoSettings
from gcs.gpp.optim.pso import Pso, PsoSettings
from gcs.gpp.optim.pso_cma import PsoCma, PsoCmaSettings
from gcs.gpp.optim.pso_pockets import PsoPockets, PsoPocketsSettings
from shared.planning import PlannerStatus, Termination

_REGISTRY: dict[str, tuple[type, Any]] = {
    "aco_r": (AcoR, AcoRSettings()),
    "pso": (Pso, PsoSettings()),
    "ga": (Ga, GaSettings()),
    "igwo": (IGwo, IGwoSettings()),
    "cmaes": (CmaEs, CmaEsSettings()),
    "pso_cma": (PsoCma, PsoCmaSettings()),
    "pso_pockets": (PsoPockets, PsoPocketsSettings()),
}
ALGORITHMS: tuple[str, ...] = tuple(_REGISTRY)


def make_optimizer(name: str, overrides: dict[str, Any] | None = None) -> Optimizer:
    """The optimizer ``name`` with Tab. 5.7 settings, some replaced by ``overrides``."""
    if name not in _REGISTRY:
        raise GppError(f"optimizer.algorithm: {name!r} is not one of {', '.join(ALGORITHMS)}")
    cls, default = _REGISTRY[name]
    return cls(with_overrides(default, overrides, f"optimizer.settings[{name}]"))  # type: ignore[no-any-return]


__all__ = ["ALGORITHMS", "Bounds", "Objective", "OptimResult", "Optimizer", "PlannerStatus",
           "Termination", "make_optimizer", "AcoRSettings", "PsoSettings", "GaSettings",
           "IGwoSettings", "CmaEsSettings", "PsoCmaSettings", "PsoPocketsSettings"]
