"""When an optimised design is an optimum: one verdict from feasibility and the KKT residual
(:mod:`pkm_pin.design.optimize`), whatever the optimiser's own message says."""

from __future__ import annotations

__all__ = ["KKT_TOL", "design_verdict"]

#: a feasible design is an optimum when its scaled KKT residual is at most this (relative to
#: |grad J| ~ 1 at the start: SLSQP at tol = 1e-10 stops ~1e-5 from it, trust-constr ~1e-4)
KKT_TOL = 1e-4


def design_verdict(feasible: bool, kkt: float, kkt_tol: float) -> tuple[bool, str]:
    """Whether a final design is an optimum (feasible, scaled KKT residual ``kkt`` at most
    ``kkt_tol``), and that one verdict in words."""
    if not feasible:
        return False, "infeasible: no design in the varied ranges meets every constraint"
    if kkt <= kkt_tol:
        return True, f"optimum: feasible, KKT residual {kkt:.2e} <= {kkt_tol:g} (scaled)"
    return False, (
        f"not an optimum: feasible, but the KKT residual {kkt:.2e} > {kkt_tol:g} (scaled): "
        "more iterations (maxiter), another start or method may improve it"
    )
