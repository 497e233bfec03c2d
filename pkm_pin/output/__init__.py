"""Results on paper and for other tools: plots (:mod:`~pkm_pin.output.plots`,
:mod:`~pkm_pin.output.mode_plots`, matplotlib, the ``plot`` extra) and plain-array exports of
the model and its modes (:mod:`~pkm_pin.output.export`). Pages in the browser are
:mod:`pkm_pin.viewer`."""
