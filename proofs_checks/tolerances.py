"""The rounding allowances of the numeric comparisons on simulated runs, each defined once.

A run is computed in IEEE binary64, so a claim that holds exactly can miss by a rounding error
on a run; these allowances say how much. The trajectory checks
(:mod:`proofs_checks.trajectories`), the observed ratio of ``gain-uniform``
(:mod:`proofs_checks.gain_law`) and the worst-case falsifier (:mod:`proofs_checks.objectives`)
read them from here, so a check and the search that attacks the same claim use one allowance.
"""

from __future__ import annotations

#: (28) V_t <= V_{t-1}: an increase up to V_TOL max(1, V) is rounding of the squared norm (26)
#: (``traj-28``: V relative to V_{t-1} per step; the falsifier's ``v-increase``: to max_t V_t)
V_TOL = 1e-12
#: (12) |b_t| >= rho |b_{t-1}|: the observed ratio may fall short of rho by RATIO_RTOL rho
#: (``gain-uniform``; the falsifier's ``min-b`` and ``min-ratio``)
RATIO_RTOL = 1e-12
#: (31) per step, |e_t| - eps_T - D_T g_t <= f0_t: an excess up to ULT_TOL (output units; the
#: falsifier's ``tail-error``: times max(1, |e_T|)) is rounding (``ultimate-31``)
ULT_TOL = 1e-9
#: (27) ||p_t|| <= ||p*|| + sqrt(V_0): the norm may exceed the bound by NORM_RTOL times the bound
#: (the falsifier's ``estimate-norm``)
NORM_RTOL = 1e-12
#: (25), (12) the policy's decision (the falsifier's ``gain-nearest``): allowance of its
#: admissibility and nearness comparisons (gain units and ratios of O(1)), above the rounding of
#: b_{t-1} + gamma c_t (a few 1e-16); the rounding of c_t's recovery from eps_t - eps_{t-1} is
#: added per step
GAIN_TOL = 1e-9
