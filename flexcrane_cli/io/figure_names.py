"""The file names of the figures of a ``simulate`` run (:func:`~.figures.history_figures`),
apart from the figures themselves so that ``simulate --no-plots``, which removes an earlier
run's figures, does not import matplotlib (docs/speed.md, start-up)."""

HISTORY_FIGURE_NAMES = ("piston_force.png", "deflections.png", "tip_response.png", "tipping.png")
