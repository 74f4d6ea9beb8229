"""Hand-written physics mutations for run_mutations.py (issue 14).

Each entry changes one thing a reader of the paper would call a different model: the
text ``old`` (which must occur exactly once in ``file``) becomes ``new``.  ``tests``
optionally narrows the suite to run (default: the whole default suite, with -x).
docs/testing.md lists the result of the last run (which test kills each).
"""

MUTATIONS = [
    dict(id="pd_19", what="sliding pressure of eq. (19) cut by 20 % (0.75 -> 0.6)",
         file="fmu_src/towedwheel/nonlinear/model.py",
         old="self.pd = 0.75 * p.mu_d", new="self.pd = 0.6 * p.mu_d"),
    dict(id="pcr_18", what="critical pressure of eq. (18) raised 5 % (0.75 -> 0.7875)",
         file="fmu_src/towedwheel/nonlinear/model.py",
         old="self.pcr = 0.75 * p.mu_s", new="self.pcr = 0.7875 * p.mu_s"),
    dict(id="charfun_d1", what="eq. (14): coefficient 4 zeta V of lambda -> 3 zeta V",
         file="fmu_src/towedwheel/linear/charfun.py",
         old="d1=S + 4.0 * z * V - 4.0", new="d1=S + 3.0 * z * V - 4.0"),
    dict(id="charfun_N", what="eq. (14): N = L^2 + 1/3 + ... -> L^2 + 1/2 + ...",
         file="fmu_src/towedwheel/linear/charfun.py",
         old="    N = L * L + 1.0 / 3.0 + S * (L * L + 1.0 + S)\n    NB = N + B",
         new="    N = L * L + 1.0 / 2.0 + S * (L * L + 1.0 + S)\n    NB = N + B"),
    dict(id="hitch_sign_ref", what="sign of the hitch inertia term m l_c wdot cos(psi) "
                                   "in the reference scheme's right-hand side",
         file="fmu_src/towedwheel/nonlinear/_kernels.py",
         old="    omdot = (-bt * om - Mt + m * lc * wdot * cp) / J\n    P_tow = u * Fy + m * lc * wdot * cp * om\n    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)\n    F_adv = 0.5 * k * (qN * qN * xd[n - 1]",
         new="    omdot = (-bt * om - Mt - m * lc * wdot * cp) / J\n    P_tow = u * Fy + m * lc * wdot * cp * om\n    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)\n    F_adv = 0.5 * k * (qN * qN * xd[n - 1]"),
    dict(id="tail_moment_ref", what="tail integral of (5) in the moment: lever arm "
                                    "(l + a + sigma) -> (l + a) at the trailing edge",
         file="fmu_src/towedwheel/nonlinear/_kernels.py",
         old="    Mt = Mp + k * sig * ((l + a + sig) * q0 + (l - a - sig) * qN) \\\n        + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL)\n    Mz = Mzp + sig * (a + sig) * (k * (qN - q0) + b * (wL - wR))\n    omdot = (-bt * om - Mt + m * lc * wdot * cp) / J\n    P_tow = u * Fy + m * lc * wdot * cp * om\n    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)\n    F_adv = 0.5 * k * (qN * qN * xd[n - 1]",
         new="    Mt = Mp + k * sig * ((l + a) * q0 + (l - a - sig) * qN) \\\n        + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL)\n    Mz = Mzp + sig * (a + sig) * (k * (qN - q0) + b * (wL - wR))\n    omdot = (-bt * om - Mt + m * lc * wdot * cp) / J\n    P_tow = u * Fy + m * lc * wdot * cp * om\n    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)\n    F_adv = 0.5 * k * (qN * qN * xd[n - 1]"),
]
