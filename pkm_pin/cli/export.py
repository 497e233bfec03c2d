"""``pkm-pin export``: the elastic model at one pose as arrays for other FE or control tools.

Examples::

    pkm-pin export ur5 --q "0 -1.2 1.5 0 0.7 0" --out model.npz
    pkm-pin export ur5 --out model.mtx   # model_K.mtx, model_M.mtx, model_expand.mtx, ...
"""

from __future__ import annotations

import argparse

from pkm_pin.cli.options import emit, header, load_model
from pkm_pin.cli.outputs import output_path, write_safely


def register(sub, add) -> None:
    """Add the ``export`` sub-command.

    Args:
        sub: the sub-parsers object of the ``pkm-pin`` parser (unused: every option comes
            from the model options).
        add: ``add(name, func, help)`` (:func:`pkm_pin.cli.options.adder`).
    """
    p = add(
        "export",
        cmd_export,
        "write K, M (SI, independent coordinates), their labels, the node positions (m) and "
        "the map from the coordinates to the nodal displacements, for other FE or control tools",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="PATH",
        help="model.npz (one numpy archive) or model.mtx (Matrix Market: model_K.mtx, "
        "model_M.mtx, model_expand.mtx, model_labels.txt, model_nodes.txt)",
    )


def cmd_export(args: argparse.Namespace) -> int:
    """``pkm-pin export``: write the model's arrays."""
    from pkm_pin.output.export import MODEL_SUFFIXES, save_model  # imported when run

    path = output_path(args.out, MODEL_SUFFIXES, "export file")
    model, info = load_model(args)
    written: list = []
    write_safely(path, lambda p: written.__setitem__(slice(None), save_model(model, p)), "--out")
    files = [str(p) for p in written]
    info.update(files=files, n_nodes=int(model.layout.n_nodes))
    text = "\n".join([header(info), "written:", *(f"  {f}" for f in files)])
    return emit(args, info, text)
