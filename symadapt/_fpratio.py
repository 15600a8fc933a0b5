"""The floating-point constants of the singularity-avoiding gain's exact test (:mod:`symadapt.gain`).

The ratio rho_test of the test |b_t| >= rho_test |b_{t-1}|, the scaling of tiny b_{t-1}
and the quotient floor q of the policy's bounded quotient: numbers chosen so that every
step of the test is exact or rounds the safe way in binary64 and in binary32
(docs/checks.md, "Floating point").
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

# The singularity-avoiding policy places the edge of the forbidden interval with rho_sel =
# rho + SELECT_MARGIN (rho_max - rho), so it passes the exact test (rho < rho_test < rho_sel)
# far above rounding; rho_sel < rho_max keeps the edge inside [gamma_min, gamma_max].
SELECT_MARGIN = 1e-3
# rho_test is the smallest binary32 number >= rho (1 + TEST_MARGIN): one constant that is
# exact in the double and in the float build, and large enough that fl(rho_test x) >= rho x
# for every normal product x in binary64 (rounding 2^-53) and binary32 (2^-24).
TEST_MARGIN = 2.0 ** -21
# |b_{t-1}| below SMALL_B is scaled by SCALE = 2^64 (exact, and representable in binary32)
# before the test, so the product rho_test |b_{t-1}| is a normal number even for subnormal
# b_{t-1}: |b| 2^64 >= 2^-1010 in binary64 (2^-85 in binary32).
SMALL_B = 2.0 ** -60
SCALE = 2.0 ** 64
# smallest admissible rho: rho_test |b| SCALE >= 2^-12 2^-1010 = 2^-1022 stays normal for every
# nonzero binary64 |b| (binary32 needs only rho >= 2^-41)
RHO_MIN = 2.0 ** -12


def rho_test_of(rho: float) -> float:
    """The ratio of the exact floating-point test: the smallest binary32 value >= rho (1 + 2^-21).

    Exact in binary32 and binary64, so the float and the double builds use the same
    constant; for every normal product x, fl(rho_test x) >= rho x in both formats
    (rounding loses at most a factor 1 - 2^-24).

    Parameters
    ----------
    rho : float
        The promised ratio (0 < rho < 1).

    Returns
    -------
    float
        rho_test.

    Examples
    --------
    >>> from symadapt.gain import rho_test_of
    >>> 0.5 < rho_test_of(0.5) < 0.5 * (1 + 2**-20)
    True
    """
    target = Fraction(rho) * (1 + Fraction(1, 2**21))
    r = np.float32(float(target))
    while Fraction(float(r)) < target:
        r = np.nextafter(r, np.float32(np.inf))
    return float(r)


def quotient_floor_of(rho_select: float, gamma_max: float) -> float:
    """q of the bounded quotient: the largest power of two <= (1 - rho_select) / (4 gamma_max).

    The policy's divisor of gamma0 = -b_{t-1}/c_t is c_t with its magnitude raised to
    q |b_{t-1}| (:meth:`SingularityAvoidingGain.select`), so |gamma0| <= 1/q (c_t != 0): a power of two
    (exact in binary32 and binary64, and |b| q is exact unless it underflows) with
    q gamma_max <= (1 - rho_select) / 4, which leaves the clamped edge unchanged.

    Parameters
    ----------
    rho_select : float
        The policy's selection ratio (< 1).
    gamma_max : float
        Its largest gain (> 0).

    Returns
    -------
    float
        q.

    Examples
    --------
    >>> from symadapt.gain import quotient_floor_of
    >>> quotient_floor_of(0.5004, 1.9)
    0.0625
    """
    return math.ldexp(1.0, math.frexp((1 - rho_select) / (4 * gamma_max))[1] - 1)
