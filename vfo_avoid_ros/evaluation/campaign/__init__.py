"""Campaigns: Monte-Carlo runs, parameter sweeps and controller comparisons from one file.

A campaign file (YAML) names the scenes, the parameters to sweep and the variants to
compare. Every key but ``scenes`` is optional::

    description: fault sweep, one fault at a time
    seed: 2                      # scene k is drawn from default_rng([seed, k])
    scenes: 60                   # scenes per sweep point and variant
    base: ../experiment1.yaml    # experiment the scenes start from (path relative to
                                 # this file); default: the built-in defaults
    scene:                       # the scene generator and its arguments
      generator: random          # random: random_scenes.scene_experiment (A1, A3)
      max_obstacles: 10          # crossing: random_scenes.crossing_experiment (A1 violated)
      duration: 50.0             # file: the base experiment, drive seed drawn per scene
      start_outside_d: true
      reference_duration: 40.0   # random, crossing: the reference ends at rest here
                                 # (default .inf: periodic); duration: the run's length
      reference_ramp: 4.0        # random, crossing: ... slowing to that rest over its
                                 # last 4 s (default 0: it stops at once)
    set:                         # fixed values for every run
      mtv3_emulator.frame_loss: 0.01
    sweep:
      mode: each                 # grid: every combination; each: one parameter at a
      parameters:                # time, the others as set; random: `samples` draws
        mtv3_emulator.transport_delay: [0.0, 0.022, 0.05]
        mtv3_emulator.pose_noise_xy: [0.0, 0.005]
    variants:                    # named sets of values, each run on the same scenes
      paper: {vfo_controller.advance_out_of_d: false}
      kanayama: {law.controller: kanayama}
    failure_when: [collision, not_converged, deadlock]

Parameters are named ``section.key`` with the sections of an experiment file:
``vfo_controller``, ``mtv3_emulator``, ``scenario``, ``law`` (the law the simulator runs,
``control.baselines``) and ``experiment`` (``duration``). In ``random`` mode each swept
parameter is a list (a choice) or one of ``{uniform: [lo, hi]}``,
``{log_uniform: [lo, hi]}``, ``{integers: [lo, hi]}`` (inclusive), ``{choice: [...]}``, and
``samples: N`` sets the number of points; point i is drawn from
``default_rng([seed, i, 101])``.

Runs are (scene, point, variant). A run's experiment is the generator's scene k with the
``set`` values, then the point's and the variant's, applied over it. The scenes are drawn
from the base alone, so every point and every variant runs on the same scenes. Each
value is checked as the experiment files are (``config.schema``) when the file is read,
and an unknown name, a bad value or a conflict (the same parameter in ``set`` and
``sweep``, or in a variant and the sweep) is a CampaignError that names the file and the
key.

The rooms: ``values`` (parameter names and values), ``spec`` (the file, parsed), ``run``
(one run simulated and judged), ``failure`` (the failure rule), ``execute`` (this
process, local processes or a Dask cluster), ``results`` (results.csv), ``folder`` (the
output folder), ``engine`` (``run_campaign``), ``report`` (summary.json, table.md,
figures) and ``from_file`` (``run_file``: a campaign file into a folder, with its report).

``execute`` runs them in this process (one worker), in local processes
(ProcessPoolExecutor, spawned, SIGINT left to the parent), or on a Dask distributed
cluster (``scheduler``: its address, or a ``distributed.Client``). ``run_campaign``
appends one row per finished run to DIR/results.csv (flushed per row). A re-run of the
same campaign into the same folder skips the runs already there (resume; ``scenes`` is
not part of the identity, so ``--scenes 10`` first and the full count later share the
first ten scenes). A different campaign into a non-empty folder is refused unless
``overwrite``. ``report.write_report`` writes the summary and the figures.
"""

from vfo_avoid_ros.evaluation.campaign.engine import CampaignResult, run_campaign
from vfo_avoid_ros.evaluation.campaign.failure import Failure, FAILURE_KINDS, failures
from vfo_avoid_ros.evaluation.campaign.from_file import run_file
from vfo_avoid_ros.evaluation.campaign.results import ResultsFile, ROW_METRICS
from vfo_avoid_ros.evaluation.campaign.spec import (
    BASE_VARIANT,
    Campaign,
    load_campaign,
    parse_campaign,
    Run,
)
from vfo_avoid_ros.evaluation.campaign.values import apply_values, CampaignError, SECTIONS

__all__ = ['apply_values', 'BASE_VARIANT', 'Campaign', 'CampaignError', 'CampaignResult',
           'Failure', 'FAILURE_KINDS', 'failures', 'load_campaign', 'parse_campaign',
           'ResultsFile', 'ROW_METRICS', 'Run', 'run_campaign', 'run_file', 'SECTIONS']
