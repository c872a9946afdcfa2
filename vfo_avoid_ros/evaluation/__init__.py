"""Evaluation: metrics of a run, the paper's figures, summaries and Monte-Carlo campaigns.

Works on traces (one array per state field) from the simulator or from a bag, never on
messages. Imports ``control`` and ``plant`` only.
"""
