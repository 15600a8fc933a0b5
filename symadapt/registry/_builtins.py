"""The builders of the built-in kinds (:mod:`symadapt.registry`): module-level functions, so
that a kind can be sent to a worker process by name and rebuilt there."""

from __future__ import annotations

import numpy as np

from ..errors import MissingBoundError, ValidationError
from .schema import LawContext


# -- gain policies (25) ------------------------------------------------------------------------
def avoid(nominal, gamma_min, gamma_max, rho):
    """SingularityAvoidingGain (25), (12)."""
    from ..gain import SingularityAvoidingGain

    return SingularityAvoidingGain(nominal=nominal, gamma_min=gamma_min, gamma_max=gamma_max, rho=rho)


def fixed(gamma):
    """FixedGain (25)."""
    from ..gain import FixedGain

    return FixedGain(gamma)


# -- bases phi (2) -----------------------------------------------------------------------------
def paper():
    """The Section 5 basis phi(y) = y^3/(1 + y^2)."""
    from ..basis import Basis

    return Basis.paper()


def linear(N):
    """phi(x) = x with N past outputs."""
    from ..basis import Basis

    return Basis.linear(N)


def poly(degree, N):
    """phi(x) = [x_i^k, k = 1..degree]."""
    from ..basis import Basis

    return Basis.polynomial(degree, N=N)


def expressions(phi, N):
    """phi from expressions in x[0]..x[N-1] separated by ';' (a model file's [plant] phi, one text)."""
    from ..basis import Basis

    return Basis.from_expressions([t.strip() for t in phi.split(";")], N=N, name="expressions")


def polyc(degree, N):
    """:func:`poly` with a constant term 1."""
    from ..basis import Basis

    return Basis.polynomial(degree, N=N, constant=True)


# -- laws --------------------------------------------------------------------------------------
def _variant(value: str):
    """The :class:`~symadapt.Variant` named ``value`` ("corrected", "printed", ...), checked."""
    from ..errors import ValidationError
    from ..law import Variant

    names = [m.value for m in Variant]
    if value not in names:
        raise ValidationError("variant", "one of " + ", ".join(repr(n) for n in names), value)
    return Variant(value)


def paper_law(ctx: LawContext, nominal, gamma_min, gamma_max, rho, variant="corrected"):
    """The paper's law (15)-(24) with the singularity-avoiding gain."""
    from ..law import AdaptiveLaw

    return AdaptiveLaw(ctx.d, variant=_variant(variant), gain=avoid(nominal, gamma_min, gamma_max, rho))


def paper_fixed(ctx: LawContext, gamma, variant="corrected"):
    """The paper's law with a fixed gain."""
    from ..law import AdaptiveLaw

    return AdaptiveLaw(ctx.d, variant=_variant(variant), gain=fixed(gamma))


def gradient(ctx: LawContext, gamma):
    """Normalized gradient."""
    from ..baselines.laws import NormalizedGradient

    return NormalizedGradient(ctx.d, gain=fixed(gamma))


def dead_zone(ctx: LawContext, gamma):
    """Fixed dead zone with the context's true bounds."""
    from ..baselines.laws import FixedDeadZone

    return FixedDeadZone(ctx.d, eps_bound=ctx.eps_bound, D_bound=ctx.D_bound, gain=fixed(gamma))


def sigma_mod(ctx: LawContext, gamma, sigma):
    """sigma-modification toward the context's initial estimate."""
    from ..baselines.laws import SigmaModification

    return SigmaModification(ctx.d, reference=tuple(ctx.initial[: ctx.d + 1]), sigma=sigma, gain=fixed(gamma))


def projection(ctx: LawContext, gamma, lower, upper, box_margin):
    """Box projection on the given box, or on a box of half-width ``box_margin`` around the
    true [theta, b] (the b interval clipped to keep the sign of b)."""
    from ..baselines.laws import BoxProjection

    d = ctx.d
    if box_margin is not None:
        m = float(box_margin)
        plant = ctx.plant
        true = np.array([*plant.theta, plant.b])
        lower, upper = true - m, true + m
        # the b interval must keep the sign of b (projection assumes it known)
        if plant.b > 0:
            lower[d] = max(lower[d], 1e-3 * abs(plant.b))
        else:
            upper[d] = min(upper[d], -1e-3 * abs(plant.b))
    elif lower is None or upper is None:
        missing = "lower" if lower is None else "upper"
        raise MissingBoundError(missing, "the known parameter box (lower and upper, or box_margin around the true "
                                "parameters): projection needs it (missing bound)", None)
    return BoxProjection(d, lower=tuple(lower), upper=tuple(upper), gamma=gamma)


def rls(ctx: LawContext, forgetting, p0, trace_max):
    """Recursive least squares."""
    from ..baselines.laws import RLS

    return RLS(ctx.d, forgetting=forgetting, p0=p0, trace_max=trace_max)


def _design(name, ctx: LawContext, model, **extra):
    from ..baselines import linearized as lz

    if model not in ("initial", "true"):
        raise ValidationError("model", "'initial' (design on the initial estimates) or 'true' (oracle)", model)
    nominal = {} if model == "true" else dict(theta=ctx.initial[: ctx.d], b=ctx.initial[ctx.d])
    extra = {k: (list(v) if isinstance(v, tuple) else v) for k, v in extra.items() if v is not None}
    return lz.design_controller(lz.Design(name), ctx.plant, y_op=ctx.setpoint, **nominal, **extra)


def pole_placement(ctx: LawContext, model, poles):
    """Pole placement on the linearized nominal model ('initial' estimates or 'true' plant)."""
    return _design("pole-placement", ctx, model, poles=poles)


def lqr_integral(ctx: LawContext, model, R):
    """LQR with integral action on the linearized nominal model."""
    return _design("lqr-integral", ctx, model, R=R)


def deadbeat(ctx: LawContext, model):
    """Deadbeat gain on the linearized nominal model."""
    return _design("deadbeat", ctx, model)
