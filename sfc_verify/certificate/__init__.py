"""A certificate that is not the paper's: a quadratic Lyapunov function of the real closed loop
(saturation, asymmetric Coulomb friction, the full SFC or PD), found by an LMI, checked on level
sets, and — when no certificate exists — the obstruction as a named witness (issue 23).

Entry point: :func:`sfc_verify.certificate.stage.certify`.
"""
