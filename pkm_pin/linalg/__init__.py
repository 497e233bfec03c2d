"""Linear algebra of the package: the decisions every layer shares (zero stiffness, zero
modes, mass normalisation, shape signs: :mod:`~pkm_pin.linalg.decisions`, re-exported here),
a pose's sparse products (:mod:`~pkm_pin.linalg.sparse_kernels`) and the block shift-invert
eigensolver (:mod:`~pkm_pin.linalg.krylov`)."""

from pkm_pin.linalg.decisions import (
    SIGN_TIE_RTOL,
    ZERO_MODE_RTOL,
    ZERO_STIFFNESS_RTOL,
    complement,
    dense,
    lu_solve,
    m_normalise,
    shape_signs,
    stiffness_null_space,
    zero_modes,
    zero_stiffness,
)

__all__ = [
    "SIGN_TIE_RTOL",
    "ZERO_MODE_RTOL",
    "ZERO_STIFFNESS_RTOL",
    "complement",
    "dense",
    "lu_solve",
    "m_normalise",
    "shape_signs",
    "stiffness_null_space",
    "zero_modes",
    "zero_stiffness",
]
