"""Limits of a campaign, checked before anything is expanded (a campaign's rows stay in memory).

``vfo_avoid campaign --scenes`` and the campaign file's ``scenes`` share MAX_SCENES.
"""

#: scenes of a campaign (each scene is a simulation and a results row per point and variant)
MAX_SCENES = 100_000
#: sweep points of a campaign file (a grid's points are counted before any is made)
MAX_POINTS = 100_000
#: runs in all: scenes x sweep points x variants
MAX_RUNS = 1_000_000
