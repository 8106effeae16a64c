"""What a run's records mean: metrics, spectra, checks, plots and reports.

``metrics`` reduces a run to its numbers (comfort, road holding, travel,
damper), with ``spectra``, ``iso2631`` (the Wk weighting) and the streaming
``accumulators`` where a run is fed chunk by chunk; ``transmissibility`` and
``linear`` give frequency responses, measured and from exact linear theory;
``validate`` checks a model against conservation, dissipation and closed
forms; ``claims`` and ``tradeoff`` compare dampers; ``plots``,
``plots_compare`` and ``report`` draw and write the results.
"""
