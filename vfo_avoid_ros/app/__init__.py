"""The command line (``vfo_avoid``) and the experiment runner on top of everything else.

``cli`` parses the verbs, ``experiment_run`` runs a recorded lockstep experiment through
the nodes and analyses its bag, ``docs`` generates the parameter tables of docs/parameters.md.
"""
