"""Linear algebra of the package: the decisions every layer shares (zero stiffness, zero
modes, mass normalisation, shape signs: :mod:`~pkm_pin.linalg.decisions`, re-exported here),
a pose's sparse products (:mod:`~pkm_pin.linalg.sparse_kernels`) and the block shift-invert
eigensolver (:mod:`~pkm_pin.linalg.krylov`)."""

from pkm_pin.linalg.decisions import *  # noqa: F403  (the decisions, re-exported)
from pkm_pin.linalg.decisions import __all__  # noqa: F401
