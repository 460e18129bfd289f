"""The modules behind scripts/ploss_plot.py (`ploss plot DIR`):

    common            InputError (exit status 2), the numpy/matplotlib check, writing a PNG
    run_data          reading and checking a `ploss run` directory
    run_figures       the figures of a `ploss run` directory
    decision_figures  the figures of a `ploss decide` directory (decision.json)

Only common imports without numpy and matplotlib; the others are imported after
common.load_libraries().
"""
