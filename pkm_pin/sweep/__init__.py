"""Maps of the first natural frequency over the workspace, and where their rows are solved.

Data flow: :mod:`~pkm_pin.sweep.grid` (cell centres, the default box) ->
:mod:`~pkm_pin.sweep.row_starts` (a start configuration per row, by continuation through
home) -> :mod:`~pkm_pin.sweep.workspace` (one row: IKP, model, modes; ``FrequencyMap``) ->
:mod:`~pkm_pin.sweep.run` (:func:`~pkm_pin.sweep.run.frequency_map`: serial, or the rows on
:mod:`~pkm_pin.sweep.executors` (local process pools started by
:mod:`~pkm_pin.sweep.workers`) or :mod:`~pkm_pin.sweep.dask_cluster`).

The one-call entry point is :func:`pkm_pin.frequency_map`.
"""
