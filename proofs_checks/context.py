r"""What a claim is checked on and how: the law, the model it belongs to, the limits, the expectation.

A claim is decided for a :class:`Context`: the law checked, the :class:`symadapt.Model` the
plant claims read their plant and bounds from (default :func:`section5`, the paper's example),
what the row is about (the law, the model's plant or a basis), the z3 budget, the length of
the runs and the row's expectation. A check reads the plant, its basis, :math:`\varepsilon` and :math:`D`
from the context, never from the paper, so the same claim object runs on any model: ``symadapt check
--model FILE`` passes the file's model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import symadapt as sa

from .evidence import Expect

#: what a row is about, and so its variant and d columns
SUBJECTS = ("law", "plant", "basis")
#: the variant column of the rows about the Section 5 plant
SECTION5_PLANT = "section 5 plant"


@lru_cache(maxsize=1)
def section5() -> sa.Model:
    r"""The Section 5 example as a :class:`symadapt.Model` (built once per process).

    Returns
    -------
    symadapt.Model
        The plant :math:`\theta = -0.5`, :math:`b = 4`, :math:`\phi(y) = y^3/(1 + y^2)`, the corrected law, the
        initial estimate :math:`[1.5, 0.5, 0, 0]` and the bounds :math:`\varepsilon = 0.5`, :math:`D = 1` of
        :func:`symadapt.paper_example`: its signals are the paper's (:func:`symadapt.paper_scenario`).
    """
    ex = sa.paper_example(seed=0)
    return sa.Model(plant=ex.plant, law=ex.law, initial=ex.initial, eps=ex.scenario.eps_bound,
                    D=ex.scenario.D_bound)


@dataclass(frozen=True)
class Context:
    """How one claim is checked.

    Attributes
    ----------
    law : symadapt.EstimatorLaw
        The law checked.
    model : symadapt.Model
        The model whose plant, basis and true bounds the claims about a plant read
        (default :func:`section5`).
    timeout_ms : int
        The z3 per-query budget, enforced as the deterministic resource limit
        ``_limits.RLIMIT_PER_MS * timeout_ms``; a query that reaches it makes the claim
        inconclusive (the row says which limit stopped it).
    quick : bool
        Shorter trajectories and Monte Carlo runs.
    expected : Expect
        What the verdict must be for the run to pass.
    subject : str
        What the row is about, one of :data:`SUBJECTS`: the law (its variant and :math:`d`), the
        model's plant ("section 5 plant", "plant NAME") or a basis ("basis NAME").
    basis : symadapt.Basis or None
        The basis of a row about a basis other than the model's (``run_all``'s extra bases).
    """

    law: sa.EstimatorLaw
    model: sa.Model
    timeout_ms: int
    quick: bool = False
    expected: Expect = Expect.INFO
    subject: str = "law"
    basis: sa.Basis | None = None

    @property
    def plant(self) -> sa.Plant:
        """The model's plant."""
        return self.model.plant

    @property
    def bounds(self) -> tuple[float, float]:
        r""":math:`(\varepsilon, D)`: the model's true bounds of (6), (7b)."""
        return self.model.eps, self.model.D

    @property
    def is_section5(self) -> bool:
        """True when the model is the paper's Section 5 example (:func:`section5`)."""
        return self.model is section5()

    @property
    def the_basis(self) -> sa.Basis:
        """The basis of a row about a basis: :attr:`basis`, else the model's plant's."""
        return self.basis if self.basis is not None else self.plant.basis

    def with_law(self, law: sa.EstimatorLaw) -> Context:
        """The same context with another law checked."""
        return self if law is self.law else replace(self, law=law)

    def model_of_law(self) -> sa.Model:
        """The model with the law checked in place of its own (the model itself when they are the same)."""
        return self.model if self.law is self.model.law else replace(self.model, law=self.law)

    def plant_law(self) -> sa.EstimatorLaw:
        """The law of a claim about the plant: the law checked, refused when its :math:`d` is not the plant's.

        Raises
        ------
        symadapt.ValidationError
            Naming ``law``.
        """
        if self.law.d != self.plant.d:
            where = "the Section 5 plant" if self.is_section5 else f"the plant {self.plant.name}"
            raise sa.ValidationError("law", f"a d = {self.plant.d} law (the claim is about {where})",
                                     f"d = {self.law.d}")
        return self.law

    def columns(self) -> tuple[str, int]:
        """The (variant, :math:`d`) columns of the row about :attr:`subject`."""
        from .evidence import variant_name

        if self.subject == "plant":
            name = SECTION5_PLANT if self.is_section5 else f"plant {self.plant.name}"
            return name, self.plant.d
        if self.subject == "basis":
            return f"basis {self.the_basis.name}", self.the_basis.d
        return variant_name(self.law), self.law.d


__all__ = ["SECTION5_PLANT", "SUBJECTS", "Context", "section5"]
