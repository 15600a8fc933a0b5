r"""The scalar inferences of ``theorem-1`` (the paper's Theorem with a quantitative Key
Technical Lemma), each an implication between real numbers that z3 proves for all values of
its symbols (the constants too: the proof does not depend on the plant's numbers).

Notation (docs/checks.md, "The Theorem"): :math:`M_t = \max_{1 \le \tau \le t} |e_\tau|` (:math:`M_0 = 0`),
:math:`r_t = f_0(t)^2 / N_t`, :math:`n = \|\chi_{t-1}\|`, :math:`Y_0 = \max |x_0|` (the initial past outputs),
:math:`Y_s = \sup |y^*|`, :math:`\bar g = \sup g_t`, :math:`\mathrm{th} = \sum |\theta_i|`, :math:`|b|` the true gain,
:math:`N` the number of past outputs in :math:`x`, :math:`s_N = \sqrt{N}`, :math:`k_0`, :math:`k_1` of (5),
:math:`\varepsilon^*`, :math:`D^*` the true bounds, :math:`\hat\varepsilon`, :math:`\hat D` the caps of Lemma a)
(:math:`\varepsilon^* + \sqrt{V_0}`, :math:`D^* + \sqrt{V_0}`):

.. math::

    \begin{aligned}
    c_2 &= (1 + \mathrm{th}/|b|)\, k_1 s_N + 1/|b| \\
    c_1 &= (1 + \mathrm{th}/|b|)\,(k_1 s_N (Y_0 + Y_s) + k_0) \\
        &\quad + (Y_s + \varepsilon^* + D^* \bar g)/|b| \\
    E &= \hat\varepsilon + \hat D \bar g \\
    s &= 1 / (2 c_2), \quad \eta = s^2 \\
    A &= 2 (E + s (1 + \bar g + c_1)) \\
    K &= V_0 / (\gamma_{\min} (2 - \gamma_{\max}) \eta)
    \end{aligned}

(so that :math:`\sqrt{\eta}\, c_2 = 1/2`).

:func:`steps` returns name -> (hypotheses, claim); :data:`CHAIN` lists them in the order of
the argument, with the rows each takes its hypotheses from.
"""

from __future__ import annotations


def _abs(x):
    import z3

    return z3.If(x >= 0, x, -x)


def _max(a, b):
    import z3

    return z3.If(a >= b, a, b)


def _constants(R):
    """:math:`c_1`, :math:`c_2`, :math:`E`, :math:`A` of the module docstring as z3 terms over the symbols in
    ``R`` (:math:`|b| > 0`)."""
    one = 1 + R["th"] / R["bb"]
    c2 = one * R["k1"] * R["sN"] + 1 / R["bb"]
    c1 = (one * (R["k1"] * R["sN"] * (R["Y0"] + R["Ys"]) + R["k0"])
          + (R["Ys"] + R["epst"] + R["Dt"] * R["gbar"]) / R["bb"])
    E = R["epsc"] + R["Dc"] * R["gbar"]
    A = 2 * (E + R["s"] * (1 + R["gbar"] + c1))
    return c1, c2, E, A


def steps(N: int, d: int) -> dict:
    r"""The scalar steps of the Theorem for a basis of :math:`d` functions of :math:`N` past outputs.

    Parameters
    ----------
    N, d : int
        The length of :math:`x` and of :math:`\phi(x)` (the two vector steps are stated in these dimensions).

    Returns
    -------
    dict
        name -> (list of z3 hypotheses, z3 claim).
    """
    import z3

    names = "th bb k0 k1 sN Y0 Ys epst Dt gbar epsc Dc s eta V0 k".split()
    R = {n: z3.Real(n) for n in names}
    c1, c2, E, A = _constants(R)
    consts = [R[n] >= 0 for n in names if n not in ("bb", "sN", "s", "eta", "k")]
    consts += [R["bb"] > 0, R["sN"] > 0, R["sN"] * R["sN"] == N, R["s"] > 0, R["eta"] == R["s"] * R["s"],
               R["k"] > 0, 2 * R["s"] * c2 <= 1]
    M, Mp, ae, ay, nx, nphi, nu, n, P, f, Nt, g, Y = z3.Reals("M Mp ae ay nx nphi nu n P f Nt g Y")
    x = [z3.Real(f"x{i + 1}") for i in range(N)]
    ph = [z3.Real(f"phi{i + 1}") for i in range(d)]
    tt = [z3.Real(f"theta{i + 1}") for i in range(d)]
    cr, cb, Bp, B, eta2, Nbar = z3.Reals("cr cb Bp B eta2 Nbar")
    rise = z3.And(ae > A, ae > Mp)
    loud = f * f > R["eta"] * Nt
    out = {
        # |x_i| <= Y for each past output, ||x|| = nx  =>  nx <= sqrt(N) Y
        "past outputs": ([Y >= 0, nx >= 0, nx * nx == sum(xi * xi for xi in x), R["sN"] > 0, R["sN"] * R["sN"] == N,
                          *[_abs(xi) <= Y for xi in x]], nx <= R["sN"] * Y),
        # sum_i |theta_i||phi_i| <= (sum_i |theta_i|) ||phi||
        "theta-phi": ([nphi >= 0, nphi * nphi == sum(p * p for p in ph)],
                      sum(_abs(t) * _abs(p) for t, p in zip(tt, ph, strict=True))
                      <= sum(_abs(t) for t in tt) * nphi),
        # (5), (32), (18): ||chi_{t-1}|| <= c1 + c2 M_t (|y_tau| <= Y0 + Ys + M_t for tau < t, |y_t| <= Ys + M_t)
        "growth (33)": (consts + [M >= 0, nx >= 0, nx <= R["sN"] * (R["Y0"] + R["Ys"] + M),
                                  nphi >= 0, nphi <= R["k1"] * nx + R["k0"], P >= 0, P <= R["th"] * nphi,
                                  0 <= g, g <= R["gbar"], ay >= 0, ay <= R["Ys"] + M, nu >= 0,
                                  R["bb"] * nu <= ay + P + R["epst"] + R["Dt"] * g,
                                  n >= 0, n * n == nphi * nphi + nu * nu],
                        n <= c1 + c2 * M),
        # ultimate-step with eps' = eps^, D' = D^ (Lemma a) caps), g_t <= gbar:  |e_t| <= f0_t + E
        "dead-zone cap": ([ae >= 0, 0 <= g, g <= R["gbar"], R["Dc"] >= 0, ae - R["epsc"] - R["Dc"] * g <= f],
                          ae <= f + R["epsc"] + R["Dc"] * R["gbar"]),
        # the normalization bound on the law's graph, g_t <= gbar:  N_t <= (1 + gbar + n)^2
        "normalization": ([n >= 0, 0 <= g, g <= R["gbar"], Nt > 0, Nt <= (1 + g + n) * (1 + g + n)],
                          Nt <= (1 + R["gbar"] + n) * (1 + R["gbar"] + n)),
        # the key step: a quiet step (r_t <= eta) cannot make a new maximum above A
        "no new max above A": (consts + [Mp >= 0, ae >= 0, M == _max(Mp, ae), ae <= f + E, Nt > 0,
                                         Nt <= (1 + R["gbar"] + n) * (1 + R["gbar"] + n), n >= 0,
                                         n <= c1 + c2 * M, f * f <= R["eta"] * Nt, ae > A], ae <= Mp),
        # rises are loud (the contrapositive above), so their count c^rise_t <= c^loud_t by induction
        "count rises": ([cr <= cb, z3.Implies(rise, loud)],
                        cr + z3.If(rise, 1, 0) <= cb + z3.If(loud, 1, 0)),
        # ratio-30 at eta: eta c^loud <= S <= V_0/k  =>  c^loud <= K = V_0/(k eta)
        "K": ([R["k"] > 0, R["eta"] > 0, cb >= 0, R["eta"] * cb * R["k"] <= R["V0"]],
              cb <= R["V0"] / (R["k"] * R["eta"])),
        # the running maximum stays below B_t = max(A, |e| at the rises so far): induction step
        "bounded running max": ([Mp <= Bp, A <= Bp, M == _max(Mp, ae), B == z3.If(rise, _max(Bp, ae), Bp)],
                                z3.And(M <= B, A <= B)),
        # and its base: M_0 = 0 <= B_0 = A
        "base": (consts, A >= 0),
        # |y_t| <= Ys + M_t and |u_{t-1}| <= ||chi_{t-1}|| <= c1 + c2 M_t <= c1 + c2 sup M
        "outputs and inputs": (consts + [ae >= 0, M >= ae, B >= M, ay <= R["Ys"] + ae, nu >= 0, n >= 0,
                                         nu * nu <= n * n, n <= c1 + c2 * M],
                               z3.And(ay <= R["Ys"] + B, nu <= c1 + c2 * B)),
        # (35): with N_t <= Nbar (bounded chi), f0_t^2 > eta' implies r_t > eta'/Nbar, so #{f0^2 > eta'} is finite
        "(35)": ([eta2 > 0, Nt >= 1, Nt <= Nbar, f * f > eta2], f * f * Nbar > eta2 * Nt),
    }
    return out


#: the steps in the order of the argument: (step, the rows its hypotheses come from)
CHAIN = (
    ("past outputs", "definition of x_{t-1} (2), |y_tau| <= |e_tau| + Ys"),
    ("theta-phi", "Cauchy-type bound on theta^T phi"),
    ("growth (33)", "sector-5, bound-32, (18)"),
    ("dead-zone cap", "ultimate-step, lemma-a (caps), controller-11 (e_t = -ebar_t)"),
    ("normalization", "normalization (the law's N_t, z3 on its graph)"),
    ("no new max above A", "growth (33), dead-zone cap, normalization"),
    ("count rises", "no new max above A (contrapositive)"),
    ("K", "ratio-30 (count, telescoping, sum bound), gain-25"),
    ("bounded running max", "count rises, K"),
    ("base", "M_0 = 0"),
    ("outputs and inputs", "bounded running max, growth (33)"),
    ("(35)", "outputs and inputs, normalization, ratio-30"),
)
