"""The pose's sparse products (pkm_pin.linalg.sparse_kernels) give bit for bit what scipy's
public operators give, and the package uses no private interface of a dependency."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from tolerances import EPS

import pkm_pin as pp
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.condensation import condense_sparse
from pkm_pin.elastic.model import condensed_coordinates
from pkm_pin.elastic.projection import project_pair
from pkm_pin.linalg.sparse_kernels import (
    csc,
    csr,
    csr_columns,
    matmat,
    matvecs,
    to_csc,
    transpose,
)
from pkm_pin.spec.resolve import resolve_spec


def _random(m, n, density, seed, empty_rows=()):
    A = sp.random(m, n, density=density, random_state=seed, format="csr")
    A = A.tolil()
    for r in empty_rows:
        A[r, :] = 0
    A = A.tocsr()
    A.eliminate_zeros()
    return A


def _same(A, B):
    assert A.format == B.format and A.shape == B.shape
    assert np.array_equal(A.indptr, B.indptr)
    assert np.array_equal(A.indices, B.indices)
    assert np.array_equal(A.data, B.data)  # bitwise: the same kernel on the same arrays


def test_no_private_interface_of_a_dependency():
    """No ``scipy.*._*`` (or any other library's private module) import, no write to a
    private attribute of another library's object, anywhere in the package (issue 25)."""
    import re
    from pathlib import Path

    root = Path(pp.__file__).parent
    private_import = re.compile(
        r"^\s*(from|import)\s+(scipy|numpy|pinocchio|meshcat)(\.\w+)*\._\w*", re.M
    )
    private_write = re.compile(r"\.(_shape|maxprint|_\w+)\s*=(?!=)")
    found = []
    for path in root.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        found += [f"{path.name}: {m.group(0).strip()}" for m in private_import.finditer(text)]
        for m in private_write.finditer(text):
            line = text[text.rfind("\n", 0, m.start()) + 1 : text.find("\n", m.end())]
            if not re.match(r"\s*self\.", line):  # a class's own private state is fine
                found.append(f"{path.name}: {line.strip()}")
    assert not found, found


@pytest.mark.parametrize("seed", range(3))
def test_matmat_is_scipys_product(seed):
    A = _random(40, 30, 0.15, seed, empty_rows=(0, 17, 39))
    B = _random(30, 25, 0.2, seed + 10, empty_rows=(5,))
    _same(matmat(A, B), (A @ B).tocsr())


def test_to_csc_and_transpose_are_scipys():
    A = _random(40, 30, 0.15, 4, empty_rows=(3, 39))
    C = matmat(A, _random(30, 30, 0.2, 5))  # unsorted row indices, as products leave them
    _same(to_csc(C), C.tocsc())
    _same(transpose(C), C.T.tocsr())
    assert to_csc(C).has_sorted_indices and transpose(C).has_sorted_indices


def test_csr_columns_selects_exactly():
    A = _random(40, 30, 0.2, 6, empty_rows=(0, 38, 39))  # trailing empty rows
    cols = np.array([1, 4, 5, 20, 29])
    S = csr_columns(A, cols)
    assert S.shape == (40, 5)
    assert np.array_equal(S.toarray(), A.toarray()[:, cols])
    # each row keeps A's order of entries: a product with it sums as with A @ E
    E = sp.csr_matrix((np.ones(5), (cols, np.arange(5))), shape=(30, 5))
    K = _random(50, 40, 0.2, 7)
    _same(to_csc(matmat(K, S)), (K @ (A @ E)).tocsc())


def test_csr_and_csc_build_what_the_constructor_builds():
    data, ind, ptr = np.arange(1.0, 4.0), np.array([2, 0, 1], np.int32), np.array([0, 1, 3])
    for make, cls in ((csr, sp.csr_matrix), (csc, sp.csc_matrix)):
        shape = (2, 3) if cls is sp.csr_matrix else (3, 2)
        A, B = make(data, ind, ptr, shape), cls((data, ind, ptr), shape=shape)
        assert type(A) is type(B) and np.array_equal(A.toarray(), B.toarray())
        assert A.indptr.dtype == np.int32 and A.indices.dtype == np.int32


@pytest.mark.parametrize("fmt", ["csr", "csc"])
def test_matvecs_is_scipys_product(fmt):
    A = _random(40, 30, 0.2, 8, empty_rows=(2,)).asformat(fmt)
    X = np.random.default_rng(0).standard_normal((30, 4))
    assert np.array_equal(matvecs(A, X), A @ X)
    assert np.array_equal(matvecs(A, X[:, 1]), A @ X[:, 1])
    assert np.array_equal(matvecs(A, X.T.copy().T), A @ X)  # a column-major block


def test_other_operands_go_through_scipy():
    """CSC (or COO) operands are not read as CSR (a square CSC read as CSR is its transpose),
    and mismatched shapes are refused, as scipy's operators do."""
    A = _random(6, 5, 0.4, 11).tocsc()
    B = _random(5, 4, 0.4, 12)
    assert np.array_equal(matmat(A, B).toarray(), (A @ B).toarray())
    S = _random(5, 5, 0.5, 13)
    assert np.array_equal(to_csc(S.tocoo()).toarray(), S.toarray())
    assert np.array_equal(transpose(S.tocsc()).toarray(), S.toarray().T)
    with pytest.raises(ValueError, match="do not match"):
        matmat(_random(6, 5, 0.4, 14), _random(4, 4, 0.4, 15))


def test_project_pair_takes_any_sparse_format():
    T = _random(8, 5, 0.5, 16)
    K = _random(8, 8, 0.5, 17)
    K = K + K.T  # symmetric, as raw stiffness matrices are
    ref = (T.T @ K @ T).toarray()
    # the same products, perhaps in another order: within 2 gamma_8 |T|^T |K| |T| of ref
    tol = 2 * 8 * EPS * (abs(T).T @ abs(K) @ abs(T)).toarray()
    for fmt in ("csr", "csc", "coo"):
        P, _ = project_pair(T.asformat(fmt), K.asformat(fmt), K.asformat(fmt))
        assert np.all(np.abs(P.toarray() - ref) <= tol)


def test_the_3t1r_condensation_is_scipys_products():
    """The 3T1R's projection and condensation, through these functions, equal the model's."""
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    model = pp.build_model(pp.build_layout(robot, resolve_spec(robot)))
    el, st = model.elimination, model.structure
    Kr, Mr = raw_matrices(st, dense=False)
    cond = condensed_coordinates(st, el)
    K, M = condense_sparse(el.T, Kr, Mr, cond)[:2]
    assert np.array_equal(K.toarray(), model.K.toarray())
    assert np.array_equal(M.toarray(), model.M.toarray())
