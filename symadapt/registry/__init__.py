"""Named kinds of gain policies, bases and laws: one table behind every spelling.

The command line (``--gain avoid:1,0.1,1.9,0.5``, ``--basis poly:3:2``), the campaign TOML
(``[[laws]] kind = "rls"``, ``[[plants]] basis = "linear"``) and
:func:`symadapt.campaign.build_law` all resolve names here. A :class:`Kind` holds the
builder, the option schema (name, accepted types, default, help) and the spelling shown in
messages; :meth:`Registry.register` adds one, so a user can make their own policy or law
available under a name without editing the package::

    from symadapt.registry import GAINS, Option
    GAINS.register("clamped", MyClampedGain, options=(Option("gamma", float, 1.0),))

Laws are built for a context (:class:`LawContext`: the dimension, the plant, the bounds and
the initial estimate of a campaign cell), since some baselines need prior knowledge.
"""

from __future__ import annotations

from . import _builtins as _b
from .schema import REQUIRED, Kind, LawContext, Option, Registry

__all__ = ["BASES", "GAINS", "LAWS", "REQUIRED", "Kind", "LawContext", "Option", "Registry"]

#: The gain policies (25): "avoid" (alias "singularity-avoiding": SingularityAvoidingGain) and "fixed" (FixedGain).
GAINS = Registry("gain")
GAINS.register("avoid", _b.avoid, options=(
    Option("nominal", float, 1.0, "the preferred gain"), Option("gamma_min", float, 0.1, "lower end of (25)"),
    Option("gamma_max", float, 1.9, "upper end of (25)"), Option("rho", float, 0.5, "|b_t| >= rho |b_{t-1}|")),
    help="SingularityAvoidingGain: the gain nearest to nominal with |b_t| >= rho |b_{t-1}|",
    spelling="avoid, avoid:NOMINAL,GMIN,GMAX,RHO", aliases=("singularity-avoiding",))
GAINS.register("fixed", _b.fixed, options=(Option("gamma", float, REQUIRED, "the gain, in (0, 2)"),),
               help="FixedGain: gamma_t = gamma (no singularity protection)", spelling="fixed:GAMMA")

#: The bases phi (2): "paper", "linear", "poly" (alias "polynomial"), "polyc" and "expressions"
#: (the basis of a model file, phi given as text).
BASES = Registry("basis")
BASES.register("paper", _b.paper, help="phi(y) = y^3/(1 + y^2) of Section 5 (N = 1, d = 1)")
BASES.register("linear", _b.linear, options=(Option("N", int, 1, "number of past outputs"),),
               help="phi(x) = x, an ARX-type model (d = N)", spelling="linear:N")
BASES.register("poly", _b.poly, options=(Option("degree", int, REQUIRED, "highest power"),
                                          Option("N", int, 1, "number of past outputs")),
               help="phi(x) = [x_i^k, k = 1..degree] (C2 for degree >= 2)", spelling="poly:DEGREE[:N]",
               aliases=("polynomial",))
BASES.register("polyc", _b.polyc, options=(Option("degree", int, REQUIRED, "highest power"),
                                            Option("N", int, 1, "number of past outputs")),
               help="poly with a constant term 1", spelling="polyc:DEGREE[:N]")
BASES.register("expressions", _b.expressions,
               options=(Option("phi", str, REQUIRED, "the basis functions, expressions in x[0]..x[N-1] separated "
                               "by ';' (docs/model_file.md)"),
                        Option("N", int, 1, "number of past outputs")),
               help="phi from expressions, as a model file's [plant] phi (a campaign plant of a model file)",
               spelling="expressions:PHI1;PHI2;...[:N]")

_GAMMA = Option("gamma", float, 1.0, "the fixed gain gamma (25)")
_MODEL = Option("model", str, "initial", "'initial' (design on the initial estimates) or 'true' (an oracle)")
#: The laws of campaigns: the paper's law (with an avoiding or a fixed gain), the baselines of
#: :mod:`symadapt.baselines` and the fixed-gain designs on the linearized nominal model.
LAWS = Registry("law")
_VARIANT = Option("variant", str, "corrected", "the reading of the printed paper: corrected, printed-dead-zone, "
                  "printed-normalization or printed (docs/errata.md)")
LAWS.register("paper", _b.paper_law, options=(*GAINS["avoid"].options, _VARIANT),
              help="the paper's law (15)-(24), corrected, with the singularity-avoiding gain (25)")
LAWS.register("paper-fixed-gain", _b.paper_fixed, options=(_GAMMA, _VARIANT),
              help="the paper's law with a fixed gamma (no singularity protection)")
LAWS.register("gradient", _b.gradient, options=(_GAMMA,), help="normalized gradient, no dead zone")
LAWS.register("dead-zone", _b.dead_zone, options=(_GAMMA,), help="fixed dead zone with the true bounds eps, D")
LAWS.register("sigma-mod", _b.sigma_mod, options=(_GAMMA, Option("sigma", float, 0.01, "leakage in (0, 1)")),
              help="sigma-modification toward the initial estimate")
LAWS.register("projection", _b.projection, options=(
    _GAMMA, Option("lower", list, None, "box corner [theta, b]"), Option("upper", list, None, "box corner"),
    Option("box_margin", float, None, "box of this half-width around the true [theta, b]")),
    help="normalized gradient with projection onto a known box")
LAWS.register("rls", _b.rls, options=(Option("forgetting", float, 1.0, "lambda in (0, 1]"),
                                      Option("p0", float, 100.0, "P_0 = p0 I"),
                                      Option("trace_max", float, 1e4, "bound on trace(P_t)")),
              help="recursive least squares with a bounded covariance")
LAWS.register("pole-placement", _b.pole_placement, options=(
    _MODEL, Option("poles", list, None, "closed-loop poles (default 0.5, 0.45, ...)")), adaptive=False,
    help="fixed gain by pole placement on the linearized nominal model")
LAWS.register("lqr-integral", _b.lqr_integral, options=(_MODEL, Option("R", float, 1.0, "input weight")),
              adaptive=False, help="fixed gain LQR with integral action on the linearized nominal model")
LAWS.register("deadbeat", _b.deadbeat, options=(_MODEL,), adaptive=False,
              help="fixed deadbeat gain on the linearized nominal model")
