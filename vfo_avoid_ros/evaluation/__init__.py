"""Evaluation: metrics of a run, the paper's figures, summaries and campaigns.

Works on traces (one array per state field) from the simulator or from a bag, never on
messages. ``campaign`` is the one campaign engine (Monte-Carlo runs, sweeps, controller
comparisons); ``random_scenes`` draws the scenes it runs. Imports ``plant``, ``control``
and ``config`` only.
"""
