r"""How fast a basis grows: linear growth (C1), under which the sector bound (5) holds, or
faster growth (C2), under which it fails.

.. math::

    \begin{aligned}
    &(5) && \|\phi(x)\|_2 \le k_1 \|x\|_2 + k_0 \text{ for all } x && (\text{C1}: \beta \le 1) \\
    &(\text{C2}) && \|\phi(x)\| \text{ grows like } \|x\|^\beta \text{ with } \beta > 1 && (\text{no finite } k_1)
    \end{aligned}

The stability result of the paper (BIBO stability of the loop, (32)-(34)) rests on (5). This
module decides which condition a basis meets from its own CasADi expression, with one rule
used everywhere: the checks (``proofs_checks.sector.sector_constants``, which adds the
constants :math:`k_0`, :math:`k_1` and their proof), and the warning the loop entry points issue
(:func:`warn_if_not_c1`: :func:`symadapt.simulate`, :func:`symadapt.simulate_batch` and so
campaigns, :func:`symadapt.codegen.generate`, :class:`symadapt.AdaptiveController`,
:func:`symadapt.estimate_offline`).

The rule (:func:`measure_growth`):

1. :math:`\|\phi\|` is sampled on rays (both directions for N = 1; axes, diagonals and seeded random
   directions otherwise) at geometric radii from 1e-3 to :data:`R_MAX`; a non-finite value
   anywhere means (C2) (:math:`\phi` is not even bounded on bounded sets);
2. the symbolic growth exponent :math:`\beta = \lim_{x \to \pm\infty} \log|\phi_i(x)| / \log|x|` (sympy,
   N = 1), when sympy decides it, settles the condition: (C1) iff :math:`\beta \le 1`;
3. otherwise the numeric exponent, the slope of :math:`\log \max \|\phi\|` against :math:`\log r` over the outer
   two decades, does: (C1) iff :math:`\beta \le 1 +` :data:`BETA_TOL`.

:func:`growth` caches the decision per basis (in memory, and on disk next to the compiled
batch libraries, so that worker processes of a campaign do not sample again).
"""

from __future__ import annotations

import enum
import hashlib
import json
import math
import threading
import warnings
import weakref
from dataclasses import dataclass

import numpy as np

from ._compiled import cache, usable_cache_dir
from .basis import Basis
from .errors import ParameterTypeError, SymadaptWarning

#: largest radius sampled
R_MAX = 1e6
#: growth exponents up to 1 + BETA_TOL count as linear (C1) in the numeric estimate
BETA_TOL = 0.05
#: random directions sampled for N > 1 (besides the axes and the diagonal)
N_DIRECTIONS = 64
#: radii per ray, geometric from 1e-3 to R_MAX: dense enough to resolve oscillating bases
#: (e.g. y sin y, whose peaks set k1 in proofs_checks.sector) on the outer decade
N_RADII_1D = 200_001
N_RADII = 2_001
#: changes whenever the rule changes (the disk cache keys on it)
RULE_VERSION = 1


class Condition(str, enum.Enum):
    """The growth condition a basis meets (compares equal to its value, ``"C1"`` or ``"C2"``)."""

    C1 = "C1"
    """Linear growth: the sector bound (5) holds for some finite :math:`k_0`, :math:`k_1`."""
    C2 = "C2"
    r"""Faster than linear growth (or :math:`\phi` not finite somewhere): no finite :math:`k_1` exists."""


class GrowthWarning(SymadaptWarning):
    """The basis grows faster than linearly ((C2)): the paper's stability result does not cover the loop.

    Issued once per basis (and process) by the loop entry points (see :mod:`symadapt.growth`).
    The run, the code or the estimate is still produced; the closed loop may leave every bound.
    """


@dataclass(frozen=True)
class Growth:
    r"""The growth of a basis and the condition it meets.

    Attributes
    ----------
    condition : Condition
        (C1) or (C2), by the rule of :mod:`symadapt.growth`.
    beta : float
        The numeric growth exponent :math:`\beta` (slope over the outer two decades; inf when :math:`\phi` is not
        finite on those radii).
    beta_symbolic : float or None
        The exponent from sympy limits (N = 1), when sympy decided it.
    finite : bool
        Whether :math:`\phi` was finite at every sample.
    samples : int
        Number of sampled states.
    """

    condition: Condition
    beta: float
    beta_symbolic: float | None
    finite: bool
    samples: int

    @property
    def detail(self) -> str:
        """One line: the exponent that decided, and the condition."""
        if not self.finite:
            return "phi is not finite at some sampled state: (C2), no finite k1"
        beta = self.beta_symbolic if self.beta_symbolic is not None else self.beta
        how = "symbolic" if self.beta_symbolic is not None else "numeric"
        if self.condition is Condition.C1:
            return f"growth exponent {beta:.3g} ({how}) <= 1: (C1), the sector bound (5) holds"
        return f"growth exponent {beta:.3g} ({how}) > 1: (C2), no finite k1"


@dataclass(frozen=True)
class GrowthSamples:
    r"""The samples behind a :class:`Growth` (``proofs_checks.sector`` reuses them for k0, k1).

    The points are x = 0, then every direction times every radius, in that order; only
    the norms of :math:`x` and of :math:`\phi(x)` are kept (:math:`\phi` was evaluated a block of points at a time,
    so that memory stays bounded whatever N and d), and :meth:`points_at` rebuilds points.

    Attributes
    ----------
    directions : numpy.ndarray
        (n_dir, N) unit directions.
    radii : numpy.ndarray
        The geometric radii of every ray.
    norms : numpy.ndarray
        (1 + n_dir * n_radii,) :math:`\|\phi(x)\|` at the points (inf when it overflows, nan when
        :math:`\phi` is nan).
    x_norms : numpy.ndarray
        :math:`\|x\|` at the points.
    finite : bool
        Whether every entry of :math:`\phi` was finite at every point.
    """

    directions: np.ndarray
    radii: np.ndarray
    norms: np.ndarray
    x_norms: np.ndarray
    finite: bool

    @property
    def size(self) -> int:
        """The number of points."""
        return int(self.norms.size)

    def points_at(self, index) -> np.ndarray:
        """The points of the indices ``index``, as a (len(index), N) array."""
        return _points(self.directions, self.radii, np.asarray(index, dtype=np.int64))


#: points of one evaluation block of :func:`sample` are at most this many doubles of phi or x
_BLOCK_DOUBLES = 1 << 22


def directions(N: int, seed: int = 0) -> np.ndarray:
    """The sampling directions: +-1 for N = 1; else the axes, the diagonals and random ones.

    Parameters
    ----------
    N : int
        Number of past outputs.
    seed : int
        Seed of the random directions (N > 1).

    Returns
    -------
    numpy.ndarray
        (n_dir, N) unit vectors.
    """
    if N == 1:
        return np.array([[1.0], [-1.0]])
    rng = np.random.default_rng(seed)
    eye = np.eye(N)
    dirs = [eye, -eye, np.ones((1, N)) / math.sqrt(N), -np.ones((1, N)) / math.sqrt(N)]
    r = rng.normal(size=(N_DIRECTIONS, N))
    dirs.append(r / np.linalg.norm(r, axis=1, keepdims=True))
    return np.vstack(dirs)


def sample(basis: Basis, *, seed: int = 0) -> GrowthSamples:
    r""":math:`\phi` on the rays of :func:`directions` at the radii of the rule (and at x = 0).

    Parameters
    ----------
    basis : Basis
        The basis.
    seed : int
        Seed of the random directions (N > 1).

    Returns
    -------
    GrowthSamples
        The points and values.
    """
    N = basis.N
    dirs = directions(N, seed)
    radii = np.geomspace(1e-3, R_MAX, N_RADII_1D if N == 1 else N_RADII)
    total = 1 + dirs.shape[0] * radii.size
    block = max(1, min(total, _BLOCK_DOUBLES // max(N, basis.d)))
    fn = basis.function.map(block)
    norms, x_norms, finite = np.empty(total), np.empty(total), True
    for start in range(0, total, block):
        idx = np.arange(start, min(start + block, total))
        pts = np.zeros((block, N))
        pts[:idx.size] = _points(dirs, radii, idx)
        x_norms[idx] = np.linalg.norm(pts[:idx.size], axis=1)
        vals = np.array(fn(pts.T)).T[:idx.size]
        finite = finite and bool(np.all(np.isfinite(vals)))
        with np.errstate(over="ignore", invalid="ignore"):
            norms[idx] = np.linalg.norm(vals, axis=1)
    return GrowthSamples(dirs, radii, norms, x_norms, finite)


def _points(dirs: np.ndarray, radii: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Points ``index`` of the sampling order (x = 0, then every direction times every radius)."""
    k = np.maximum(index - 1, 0)
    pts = dirs[k // radii.size] * radii[k % radii.size][:, None]
    pts[index == 0] = 0.0
    return pts


def numeric_exponent(samples: GrowthSamples) -> float:
    r"""The slope of :math:`\log \max \|\phi\|` against :math:`\log r` over the outer two decades of radii.

    Parameters
    ----------
    samples : GrowthSamples
        From :func:`sample`.

    Returns
    -------
    float
        The exponent, inf when :math:`\phi` is not finite (or zero) on those radii.
    """
    nphi = samples.norms
    radii = samples.radii
    per_r = nphi[1:].reshape(samples.directions.shape[0], radii.size).max(axis=0)
    sel = radii >= R_MAX / 100
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log(np.maximum(per_r[sel], 1e-300))
    return float(np.polyfit(np.log(radii[sel]), lg, 1)[0]) if np.all(np.isfinite(lg)) else float("inf")


def symbolic_exponent(basis: Basis) -> float | None:
    r""":math:`\beta = \max_i \lim_{x \to \pm\infty} \log|\phi_i(x)| / \log|x|`, by sympy (N = 1 only).

    Parameters
    ----------
    basis : Basis
        The basis; its CasADi expression is translated to sympy.

    Returns
    -------
    float or None
        The exponent, or None when N > 1, the expression has an operation the sympy
        translation does not support, or sympy does not decide a limit.
    """
    if basis.N != 1:
        return None
    import sympy as sp

    from .symbolic import UnsupportedOperationError, to_sympy

    try:
        phi = to_sympy(basis.function)["phi"]
    except UnsupportedOperationError:
        return None
    x = sp.Symbol("x_0", real=True)
    beta = 0.0
    for comp in phi:
        comp = sp.piecewise_fold(comp)
        for lim in (sp.oo, -sp.oo):
            try:
                val = sp.limit(sp.log(sp.Abs(comp)) / sp.log(sp.Abs(x)), x, lim)
            except Exception:  # sympy could not decide: leave it to the numeric estimate
                return None
            if val.is_finite is not True:
                return None
            beta = max(beta, float(val))
    return beta


def classify(beta: float, beta_symbolic: float | None, finite: bool) -> Condition:
    r"""The rule: (C2) when :math:`\phi` is not finite somewhere, else the symbolic exponent when known
    (C1 iff :math:`\le 1`), else the numeric one (C1 iff :math:`\le 1 + \mathrm{BETA\_TOL}`).

    Parameters
    ----------
    beta : float
        The numeric exponent.
    beta_symbolic : float or None
        The symbolic exponent.
    finite : bool
        :math:`\phi` finite at every sample.

    Returns
    -------
    Condition
        C1 or C2.
    """
    if not finite:
        return Condition.C2
    linear = beta_symbolic <= 1.0 if beta_symbolic is not None else beta <= 1 + BETA_TOL
    return Condition.C1 if linear else Condition.C2


def measure_growth(basis: Basis, *, seed: int = 0) -> tuple[Growth, GrowthSamples]:
    """Sample and classify ``basis`` (uncached): the rule of :mod:`symadapt.growth`.

    Parameters
    ----------
    basis : Basis
        The basis.
    seed : int
        Seed of the random sampling directions (N > 1).

    Returns
    -------
    growth : Growth
        The decision.
    samples : GrowthSamples
        The samples it was made from.

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis.
    """
    if not isinstance(basis, Basis):
        raise ParameterTypeError("basis", "a symadapt.Basis", basis)
    s = sample(basis, seed=seed)
    beta = numeric_exponent(s)
    beta_sym = symbolic_exponent(basis)
    return Growth(classify(beta, beta_sym, s.finite), beta, beta_sym, s.finite, s.size), s


_LOCK = threading.Lock()
_BY_OBJECT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_BY_KEY: dict[str, Growth] = {}
_WARNED: set[str] = set()


def _key(basis: Basis) -> str:
    text = f"{RULE_VERSION}\0{basis.N}\0{basis.function.serialize()}"
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _number(value, *, none: bool = False) -> bool:
    return (value is None and none) or (isinstance(value, (int, float)) and not isinstance(value, bool)
                                        and not math.isnan(value))


def _disk_load(key: str) -> Growth | None:
    """The decision stored for ``key``, or None unless its record is signed for ``key`` and
    holds a decision the rule gives for its own numbers (then it is sampled again)."""
    data = cache.read_signed(usable_cache_dir() / f"growth_{key}.json", key)
    try:
        rec = json.loads(data) if data is not None else None
    except (ValueError, UnicodeError):
        return None
    if not isinstance(rec, dict) or not _number(rec.get("beta")) or not _number(rec.get("beta_symbolic"), none=True):
        return None
    samples, finite = rec.get("samples"), rec.get("finite")
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1 or not isinstance(finite, bool):
        return None
    beta = float(rec["beta"])
    beta_sym = None if rec["beta_symbolic"] is None else float(rec["beta_symbolic"])
    condition = classify(beta, beta_sym, finite)
    if rec.get("condition") != condition.value:
        return None
    return Growth(condition, beta, beta_sym, finite, samples)


def _disk_store(key: str, g: Growth) -> None:
    try:
        cache.write_signed(usable_cache_dir() / f"growth_{key}.json",
                           json.dumps({"condition": g.condition.value, "beta": g.beta, "beta_symbolic": g.beta_symbolic,
                                       "finite": g.finite, "samples": g.samples}).encode(), key)
    except OSError:  # a read-only cache is not an error: the decision is recomputed next time
        pass


def growth(basis: Basis) -> Growth:
    """The growth of ``basis`` by the rule of :mod:`symadapt.growth`, cached.

    Cached per basis object, per expression (two bases with the same expression share the
    entry) and on disk in the compile cache directory (``$SYMADAPT_CACHE_DIR``, ...).

    Parameters
    ----------
    basis : Basis
        The basis.

    Returns
    -------
    Growth
        The decision (seed 0).

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis.

    Examples
    --------
    >>> import symadapt as sa
    >>> from symadapt.growth import growth
    >>> growth(sa.Basis.paper()).condition, growth(sa.Basis.polynomial(2)).condition
    (<Condition.C1: 'C1'>, <Condition.C2: 'C2'>)
    """
    if not isinstance(basis, Basis):
        raise ParameterTypeError("basis", "a symadapt.Basis", basis)
    with _LOCK:
        hit = _BY_OBJECT.get(basis)
    if hit is not None:
        return hit
    key = _key(basis)
    with _LOCK:
        hit = _BY_KEY.get(key)
    if hit is None:
        hit = _disk_load(key)
        if hit is None:  # sampled outside the lock: threads of a campaign may do it at once, alike
            hit = measure_growth(basis)[0]
            _disk_store(key, hit)
    with _LOCK:
        _BY_KEY[key] = hit
        _BY_OBJECT[basis] = hit
    return hit


def warn_if_not_c1(basis: Basis, *, stacklevel: int = 3) -> Growth:
    """Issue a :class:`GrowthWarning` when ``basis`` is not (C1), once per basis expression.

    Parameters
    ----------
    basis : Basis
        The basis of the loop, controller or estimator about to be built.
    stacklevel : int
        Passed to :func:`warnings.warn` (the default points at the caller of the function
        that calls this one).

    Returns
    -------
    Growth
        The decision (:func:`growth`).

    Raises
    ------
    ParameterTypeError
        ``basis`` is not a Basis.
    """
    g = growth(basis)
    if g.condition is Condition.C2:
        key = _key(basis)
        with _LOCK:
            first = key not in _WARNED
            _WARNED.add(key)
        if first:
            warnings.warn(
                f"basis {basis.name!r} (N={basis.N}, d={basis.d}) is not (C1): {g.detail}. The paper's stability "
                "result needs the sector bound (5); this loop may leave every bound "
                "(symadapt check --claim sector-5, proofs_checks.sector.sector_constants)",
                GrowthWarning, stacklevel=stacklevel)
    return g
