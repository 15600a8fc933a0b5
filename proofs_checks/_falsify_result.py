"""The result of the worst-case falsifier (:func:`proofs_checks.falsify`): the worst run found, re-simulated."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import symadapt as sa


@dataclass(frozen=True)
class FalsifyResult:
    """The worst run found for one objective, re-simulated.

    Attributes
    ----------
    objective, claim : str
        The objective's name (:data:`~proofs_checks.objectives.OBJECTIVES`, or an
        :class:`~proofs_checks.objectives.Objective`'s ``name``) and the claim it tests (its
        ``statement``).
    worst : float
        The objective on the re-simulated worst run (for ``min-b`` the smallest |b_t|).
    violation : bool
        Whether that run breaks the claim (beyond the rounding allowance).
    t : int
        The step where ``worst`` is attained.
    margin : float
        How far the run is from breaking the claim: positive = broken (V_t - V_{t-1} less
        the allowance; rho - the smallest |b_t|/|b_{t-1}|; the excess over f0_T; ||p_t||
        less the bound).
    trajectory : symadapt.SimulationResult
        The re-simulated run (:func:`symadapt.simulate`).
    scenario : symadapt.Scenario
        Its signals (admissible: ``scenario.bounds_hold()``).
    initial : numpy.ndarray
        Its initial estimate.
    mc_best : float
        The objective on the best Monte Carlo run (re-simulated), before the optimization.
    starts : tuple of dict
        One entry per optimized start and iteration cap: the step t*, IPOPT's status and the
        re-simulated objective.
    settings : dict
        The arguments of the search.
    seconds : float
        Wall time of the search.
    """

    objective: str
    claim: str
    worst: float
    violation: bool
    t: int
    margin: float
    trajectory: sa.SimulationResult
    scenario: sa.Scenario
    initial: np.ndarray
    mc_best: float
    starts: tuple = ()
    settings: dict = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict:
        """The result as JSON-ready values (non-finite numbers as None).

        Returns
        -------
        dict
            ``objective, claim, worst, violation, t, margin, mc_best, seconds, settings,
            starts`` and ``trajectory`` (the columns of the re-simulated run with ``v`` and
            ``Delta``, and its ``status``).
        """
        r = self.trajectory
        n = len(r.t)
        traj = {k: _clean(np.asarray(a).tolist()) for k, a in r.columns().items()}
        traj.update(v=_clean(self.scenario.v[:n].tolist()), Delta=_clean(self.scenario.Delta[:n].tolist()),
                    status=r.status, initial=_clean(self.initial.tolist()))
        return {"objective": self.objective, "claim": self.claim, "worst": _clean(self.worst),
                "violation": bool(self.violation), "t": int(self.t), "margin": _clean(self.margin),
                "mc_best": _clean(self.mc_best), "seconds": float(self.seconds), "settings": self.settings,
                "starts": [_clean(s) for s in self.starts], "trajectory": traj}

    def to_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON.

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=2))
        return path

    def summary(self) -> str:
        """One paragraph: the objective, the worst value, where, and the verdict."""
        verdict = "VIOLATED" if self.violation else "not violated (none found)"
        return (f"{self.objective}: worst {self.worst:.6g} at t = {self.t} (Monte Carlo best {self.mc_best:.6g}); "
                f"claim {self.claim}: {verdict}, margin {self.margin:.3g}; {self.trajectory.status}; "
                f"{self.seconds:.2f} s")


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x
