"""Campaigns: Monte-Carlo runs, parameter sweeps and controller comparisons from one file.

A campaign file (YAML) names the scenes, the parameters to sweep and the variants to
compare. Every key but ``scenes`` is optional::

    description: fault sweep, one fault at a time
    seed: 2                      # scene k is drawn from default_rng([seed, k])
    scenes: 60                   # scenes per sweep point and variant
    base: ../experiment1.yaml    # experiment the scenes start from (path relative to
                                 # this file); default: the built-in defaults
    scene:                       # the scene generator and its arguments
      generator: random          # random: montecarlo.scene_experiment (A1, A3 hold)
      max_obstacles: 10          # crossing: montecarlo.crossing_experiment (A1 violated)
      duration: 50.0             # file: the base experiment, drive seed drawn per scene
      start_outside_d: true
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

``execute`` runs them in this process (one worker), in local processes
(ProcessPoolExecutor, spawned, SIGINT left to the parent), or on a Dask distributed
cluster (``scheduler``: its address, or a ``distributed.Client``). ``run_campaign``
appends one row per finished run to DIR/results.csv (flushed per row). A re-run of the
same campaign into the same folder skips the runs already there (resume; ``scenes`` is
not part of the identity, so ``--scenes 10`` first and the full count later share the
first ten scenes). A different campaign into a non-empty folder is refused unless
``overwrite``. ``campaign_report`` writes the summary and the figures.
"""

from __future__ import annotations

from concurrent.futures import as_completed, ProcessPoolExecutor
import csv
import dataclasses
from dataclasses import dataclass, field
import difflib
import io
import itertools
import json
import math
import multiprocessing
import os
from pathlib import Path
import re
import shutil
import signal
import threading
import time
from typing import Any, Callable, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.config.schema import coerce, validate
from vfo_avoid_ros.evaluation.metrics import compute_metrics, METRIC_KEYS
from vfo_avoid_ros.evaluation.montecarlo import (
    crossing_experiment,
    scene_experiment,
    window_flags,
)
from vfo_avoid_ros.plant.simulator import simulate
import yaml

#: experiment-file section -> attribute of Experiment ('' : the experiment itself)
SECTIONS: Dict[str, str] = {'vfo_controller': 'controller', 'mtv3_emulator': 'drive',
                            'scenario': 'scenario', 'law': 'law', 'experiment': ''}
GENERATORS: Dict[str, Tuple[str, ...]] = {
    'random': ('max_obstacles', 'duration', 'start_outside_d'),
    'crossing': ('max_obstacles', 'duration'),
    'file': (),
}
GENERATOR_DEFAULTS: Dict[str, Dict[str, Any]] = {
    'random': {'max_obstacles': 10, 'duration': 60.0, 'start_outside_d': False},
    'crossing': {'max_obstacles': 3, 'duration': 40.0},
    'file': {},
}
SWEEP_MODES = ('grid', 'each', 'random')
DISTRIBUTIONS = ('uniform', 'log_uniform', 'integers', 'choice')
FAILURE_KINDS = ('collision', 'not_converged', 'deadlock')
TOP_KEYS = ('description', 'seed', 'scenes', 'base', 'scene', 'set', 'sweep', 'variants',
            'failure_when')
#: the variant of a campaign without ``variants``
BASE_VARIANT = 'base'
_LABEL = re.compile(r'[A-Za-z0-9_.+-]+')

#: metrics of compute_metrics in a results row (the per-obstacle list is left out)
ROW_METRICS = tuple(k for k in METRIC_KEYS if k != 'min_clearance_per_obstacle_m')
#: what montecarlo.window_flags and the run add
ROW_OUTCOMES = ('converged_in_window', 'ends_in_gamma', 'deadlocked', 'saddle_events',
                'frames_lost', 'scene_issues')
ROW_TAIL = ('failed', 'seed_file', 'error', 'wall_s')
ROW_HEAD = ('run', 'scene', 'point', 'variant', 'varied')
ROW_SCENE = ('campaign_seed', 'drive_seed', 'controller', 'obstacles')
_STRING_COLUMNS = frozenset({'run', 'variant', 'varied', 'controller', 'pose_source',
                             'seed_file', 'error'})
#: the files a campaign folder holds (what ``overwrite`` removes)
OUTPUTS = ('results.csv', 'summary.json', 'campaign.json', 'campaign.yaml', 'table.md',
           'figures', 'seeds')

Values = Dict[str, Any]
_DEFAULTS = Experiment(ControllerParams(), DriveParams(), ScenarioParams())


class CampaignError(ValueError):
    """A campaign file that cannot run, or an output folder that holds another campaign."""


@dataclass(frozen=True)
class Run:
    """One run: scene ``scene`` at sweep point ``point`` with variant ``variant``."""

    scene: int
    point: int
    variant: str

    @property
    def key(self) -> str:
        return f's{self.scene}_p{self.point}_{self.variant}'


@dataclass
class Campaign:
    """A parsed, validated campaign file."""

    name: str
    scenes: int
    seed: int = 1
    description: str = ''
    base: Optional[Experiment] = None
    base_file: Optional[str] = None
    generator: str = 'random'
    generator_args: Values = field(default_factory=dict)
    fixed: Values = field(default_factory=dict)
    sweep_mode: str = 'grid'
    parameters: Tuple[str, ...] = ()
    points: List[Values] = field(default_factory=lambda: [{}])
    varied: List[str] = field(default_factory=lambda: [''])
    variants: Dict[str, Values] = field(default_factory=lambda: {BASE_VARIANT: {}})
    failure_when: Tuple[str, ...] = FAILURE_KINDS
    spec: Dict[str, Any] = field(default_factory=dict)   # the file as read (JSON-safe)

    def runs(self) -> List[Run]:
        """Every run, scene by scene (an interrupted campaign has whole scenes)."""
        return [Run(k, p, v) for k in range(self.scenes) for p in range(len(self.points))
                for v in self.variants]

    def scene(self, index: int) -> Experiment:
        """Scene ``index`` as the generator draws it (before any value is applied)."""
        args = self.generator_args
        if self.generator == 'random':
            return scene_experiment(self.seed, index, self.base, args['max_obstacles'],
                                    args['duration'], args['start_outside_d'])
        if self.generator == 'crossing':
            return crossing_experiment(self.seed, index, self.base, args['max_obstacles'],
                                       args['duration'])
        rng = np.random.default_rng([self.seed, index])
        return dataclasses.replace(self.base, drive=dataclasses.replace(
            self.base.drive, seed=int(rng.integers(2**31))))

    def values(self, run: Run) -> Values:
        """Return the values the run applies to its scene: ``set``, the point, the variant."""
        return {**self.fixed, **self.points[run.point], **self.variants[run.variant]}

    def experiment(self, run: Run) -> Experiment:
        """Return the experiment the run simulates."""
        return apply_values(self.scene(run.scene), self.values(run))

    def point_label(self, point: int) -> str:
        """Return a short label of a sweep point ('' when nothing is swept)."""
        values = self.points[point]
        short = {name: name.split('.', 1)[1] for name in self.parameters}
        if len(set(short.values())) < len(short):
            short = {name: name for name in self.parameters}
        return ', '.join(f'{short[k]}={_text(v)}' for k, v in values.items())

    def group_label(self, point: int, variant: str) -> str:
        """Return the label of the runs of one point and variant in tables and figures."""
        parts = []
        if len(self.variants) > 1 or variant != BASE_VARIANT:
            parts.append(variant)
        if len(self.points) > 1:
            parts.append(self.point_label(point))
        return ' '.join(parts) or 'all'

    def identity(self) -> Dict[str, Any]:
        """Return what two runs of 'the same campaign' share: all but the scene count."""
        spec = {k: v for k, v in self.spec.items() if k != 'scenes'}
        base = None if self.base is None else dataclasses.asdict(self.base)
        return json.loads(json.dumps({'spec': spec, 'base': base}, default=str))

    def columns(self) -> Tuple[str, ...]:
        """Return the columns of results.csv."""
        return (ROW_HEAD + self.parameters + ROW_SCENE + ROW_METRICS + ROW_OUTCOMES
                + ROW_TAIL)


# -- values ----------------------------------------------------------------------------------
def _text(value: Any) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)


def _section_fields(section: str) -> Dict[str, dataclasses.Field]:
    """Return the fields a section's keys name (``experiment``: its duration)."""
    attr = SECTIONS[section]
    if not attr:
        return {f.name: f for f in dataclasses.fields(Experiment) if f.name == 'duration'}
    return {f.name: f for f in dataclasses.fields(getattr(_DEFAULTS, attr))}


def check_name(name: Any, where: str) -> str:
    """Return ``name`` if it names a parameter of an experiment, else CampaignError."""
    if not isinstance(name, str) or '.' not in name:
        raise CampaignError(f'{where}: {name!r} is not a parameter name: write '
                            f'section.key, with a section of {sorted(SECTIONS)}')
    section, key = name.split('.', 1)
    if section not in SECTIONS:
        raise CampaignError(f'{where}: {name!r}: no section {section!r}; the sections are '
                            f'{sorted(SECTIONS)}')
    known = _section_fields(section)
    if key not in known:
        close = difflib.get_close_matches(key, list(known), n=3)
        hint = f'; did you mean {", ".join(section + "." + c for c in close)}?' if close else ''
        raise CampaignError(f'{where}: {name!r}: {section} has no parameter {key!r}{hint}')
    return name


def apply_values(experiment: Experiment, values: Mapping[str, Any]) -> Experiment:
    """Return ``experiment`` with parameters set (``section.key`` names), validated.

    ValueError names the parameter whose value is not acceptable.
    """
    changes: Dict[str, Dict[str, Any]] = {}
    duration = experiment.duration
    for name, value in values.items():
        section, key = name.split('.', 1)
        attr = SECTIONS[section]
        f = _section_fields(section)[key]
        try:
            if not attr:
                duration = float(value)
                if not (math.isfinite(duration) and duration > 0.0):
                    raise ValueError(f'duration must be finite and > 0, got {value!r}')
                continue
            changes.setdefault(attr, {})[key] = coerce(f, value)
        except (TypeError, ValueError) as err:
            raise ValueError(f'{name}: {err}') from err
    new = {}
    for attr, kwargs in changes.items():
        try:
            obj = dataclasses.replace(getattr(experiment, attr), **kwargs)
            validate(obj)
        except (TypeError, ValueError) as err:
            raise ValueError(f'{", ".join(f"{k}" for k in kwargs)}: {err}') from err
        new[attr] = obj
    return dataclasses.replace(experiment, duration=duration, **new)


# -- parsing ---------------------------------------------------------------------------------
def _mapping(value: Any, where: str) -> Dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise CampaignError(f'{where}: expected a mapping, got {value!r}')
    return dict(value)


def _integer(value: Any, where: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise CampaignError(f'{where}: expected an integer >= {low}, got {value!r}')
    return value


def _check_values(base: Experiment, values: Mapping[str, Any], where: str) -> None:
    for name in values:
        check_name(name, where)
    try:
        apply_values(base, values)
    except ValueError as err:
        raise CampaignError(f'{where}: {err}') from err


def _yaml_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _scene_args(doc: Mapping[str, Any], where: str) -> Tuple[str, Values]:
    scene = _mapping(doc.get('scene'), f'{where}: scene')
    generator = scene.pop('generator', 'random')
    if generator not in GENERATORS:
        raise CampaignError(f'{where}: scene.generator must be one of {list(GENERATORS)}, '
                            f'got {generator!r}')
    unknown = sorted(set(scene) - set(GENERATORS[generator]))
    if unknown:
        raise CampaignError(f'{where}: scene: the {generator} generator takes '
                            f'{list(GENERATORS[generator])}, not {unknown}')
    args = {**GENERATOR_DEFAULTS[generator], **scene}
    if 'max_obstacles' in args:
        _integer(args['max_obstacles'], f'{where}: scene.max_obstacles', 1)
    if 'duration' in args:
        d = args['duration']
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not 0 < d < math.inf:
            raise CampaignError(f'{where}: scene.duration must be a number > 0, got {d!r}')
        args['duration'] = float(d)
    if 'start_outside_d' in args and not isinstance(args['start_outside_d'], bool):
        raise CampaignError(f'{where}: scene.start_outside_d must be true or false')
    return generator, args


def _draw(spec: Any, rng: np.random.Generator, name: str, where: str) -> Any:
    """Draw one value of a random sweep's parameter (validating the spec)."""
    if isinstance(spec, list):
        spec = {'choice': spec}
    if not isinstance(spec, Mapping) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise CampaignError(f'{where}: {name}: in random mode give a list or one of '
                            f'{{{", ".join(d + ": ..." for d in DISTRIBUTIONS)}}}, got {spec!r}')
    kind, args = next(iter(spec.items()))
    if kind == 'choice':
        if not isinstance(args, list) or not args:
            raise CampaignError(f'{where}: {name}: choice needs a non-empty list')
        return _yaml_value(args[int(rng.integers(len(args)))])
    if (not isinstance(args, list) or len(args) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in args)
            or not args[0] <= args[1]):
        raise CampaignError(f'{where}: {name}: {kind} needs [low, high] with low <= high, '
                            f'got {args!r}')
    lo, hi = args
    if kind == 'uniform':
        return float(rng.uniform(lo, hi))
    if kind == 'integers':
        return int(rng.integers(int(lo), int(hi) + 1))
    if lo <= 0:
        raise CampaignError(f'{where}: {name}: log_uniform needs low > 0, got {lo!r}')
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _sweep(doc: Mapping[str, Any], seed: int, base: Experiment,
           where: str) -> Tuple[str, Tuple[str, ...], List[Values], List[str]]:
    sweep = _mapping(doc.get('sweep'), f'{where}: sweep')
    mode = sweep.pop('mode', 'grid')
    samples = sweep.pop('samples', None)
    params = _mapping(sweep.pop('parameters', None), f'{where}: sweep.parameters')
    if sweep:
        raise CampaignError(f'{where}: sweep: unknown keys {sorted(sweep)}; it takes mode, '
                            'parameters and (random mode) samples')
    if mode not in SWEEP_MODES:
        raise CampaignError(f'{where}: sweep.mode must be one of {list(SWEEP_MODES)}, '
                            f'got {mode!r}')
    names = tuple(check_name(n, f'{where}: sweep.parameters') for n in params)
    if mode == 'random':
        if params and samples is None:
            raise CampaignError(f'{where}: sweep: random mode needs samples: N')
        count = _integer(samples, f'{where}: sweep.samples', 1) if params else 1
        points = []
        for i in range(count):
            rng = np.random.default_rng([seed, i, 101])
            points.append({n: _draw(params[n], rng, n, f'{where}: sweep.parameters')
                           for n in names})
        varied = [''] * len(points)
    else:
        if samples is not None:
            raise CampaignError(f'{where}: sweep.samples is for random mode only')
        for n in names:
            if not isinstance(params[n], list) or not params[n]:
                raise CampaignError(f'{where}: sweep.parameters.{n}: give a non-empty list '
                                    f'of values, got {params[n]!r}')
        if mode == 'grid':
            points = [dict(zip(names, combo)) for combo in
                      itertools.product(*(params[n] for n in names))]
            varied = [''] * len(points)
        else:
            points = [{n: v} for n in names for v in params[n]]
            varied = [n for n in names for _ in params[n]]
        points = points or [{}]
        varied = varied or ['']
    points = [{k: _yaml_value(v) for k, v in p.items()} for p in points]
    for i, point in enumerate(points):
        _check_values(base, point, f'{where}: sweep point {i} {point}')
    return mode, names, points, varied


def parse_campaign(doc: Any, name: str, where: str = '<campaign>',
                   base: Optional[Experiment] = None,
                   base_file: Optional[str] = None) -> Campaign:
    """Build and validate a Campaign from a parsed campaign file.

    ``base`` is the experiment the ``base`` key names, already loaded (``load_campaign``
    loads it). CampaignError names ``where`` and the key at fault.
    """
    if not isinstance(doc, Mapping):
        raise CampaignError(f'{where}: a campaign file is a mapping of {list(TOP_KEYS)}')
    unknown = sorted(set(doc) - set(TOP_KEYS))
    if unknown:
        raise CampaignError(f'{where}: unknown keys {unknown}; a campaign file takes '
                            f'{list(TOP_KEYS)}')
    if 'scenes' not in doc:
        raise CampaignError(f'{where}: scenes: N is required')
    scenes = _integer(doc['scenes'], f'{where}: scenes', 1)
    seed = _integer(doc.get('seed', 1), f'{where}: seed', 0)
    description = doc.get('description') or ''
    if not isinstance(description, str):
        raise CampaignError(f'{where}: description must be text')
    if doc.get('base') is not None and base is None:
        raise CampaignError(f'{where}: base: {doc["base"]!r} was not loaded')
    generator, args = _scene_args(doc, where)
    if generator == 'file' and base is None:
        raise CampaignError(f'{where}: scene.generator file needs base: an experiment file')
    check = base if base is not None else _DEFAULTS
    fixed = {check_name(k, f'{where}: set'): _yaml_value(v)
             for k, v in _mapping(doc.get('set'), f'{where}: set').items()}
    _check_values(check, fixed, f'{where}: set')
    mode, names, points, varied = _sweep(doc, seed, check, where)
    clash = sorted(set(names) & set(fixed))
    if clash:
        raise CampaignError(f'{where}: {clash} both in set and in sweep')
    variants: Dict[str, Values] = {}
    raw = doc.get('variants')
    if raw is not None:
        for label, values in _mapping(raw, f'{where}: variants').items():
            if not isinstance(label, str) or not _LABEL.fullmatch(label):
                raise CampaignError(f'{where}: variants: label {label!r}: use letters, '
                                    'digits and _ . + -')
            values = {check_name(k, f'{where}: variants.{label}'): _yaml_value(v)
                      for k, v in _mapping(values, f'{where}: variants.{label}').items()}
            clash = sorted(set(values) & set(names))
            if clash:
                raise CampaignError(f'{where}: variants.{label}: {clash} are swept too')
            _check_values(check, {**fixed, **values}, f'{where}: variants.{label}')
            variants[label] = values
        if not variants:
            raise CampaignError(f'{where}: variants: give at least one, or leave it out')
    failure = doc.get('failure_when', list(FAILURE_KINDS))
    if not isinstance(failure, list) or not set(failure) <= set(FAILURE_KINDS):
        raise CampaignError(f'{where}: failure_when: a list of {list(FAILURE_KINDS)}, got '
                            f'{failure!r}')
    spec = json.loads(json.dumps(dict(doc), default=str))
    return Campaign(name=name, scenes=scenes, seed=seed, description=description.strip(),
                    base=base, base_file=base_file, generator=generator, generator_args=args,
                    fixed=fixed, sweep_mode=mode, parameters=names, points=points,
                    varied=varied, variants=variants or {BASE_VARIANT: {}},
                    failure_when=tuple(failure), spec=spec)


def load_campaign(path: Path,
                  load_experiment: Optional[Callable[[Path], Experiment]] = None,
                  scenes: Optional[int] = None) -> Campaign:
    """Read and validate a campaign file; ``scenes`` overrides its scene count.

    ``load_experiment`` reads the experiment file its ``base`` names
    (``config.params_file.load_experiment``; this room cannot import it).
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except yaml.YAMLError as err:
        raise CampaignError(f'{path}: not valid YAML: {err}') from err
    except OSError as err:
        raise CampaignError(f'{path}: {err.strerror}') from err
    base = base_file = None
    if isinstance(doc, Mapping) and doc.get('base') is not None:
        if not isinstance(doc['base'], str):
            raise CampaignError(f'{path}: base: the path of an experiment file')
        base_path = (path.parent / doc['base']).resolve()
        if load_experiment is None:
            raise CampaignError(f'{path}: base: no experiment-file reader given')
        try:
            base = load_experiment(base_path)
        except (OSError, ValueError) as err:
            raise CampaignError(f'{path}: base: {err}') from err
        base_file = str(base_path)
    if scenes is not None:
        if not isinstance(doc, Mapping):
            raise CampaignError(f'{path}: a campaign file is a mapping')
        doc = {**doc, 'scenes': scenes}
    return parse_campaign(doc, path.stem, str(path), base, base_file)


# -- one run ---------------------------------------------------------------------------------
def run_one(campaign: Campaign, run: Run) -> Dict[str, Any]:
    """Simulate one run and return its results row (every metric from the true pose).

    The metrics are those ``vfo_avoid simulate`` writes to summary.json for the same
    experiment. An exception becomes the row's ``error``.
    """
    t0 = time.perf_counter()
    row: Dict[str, Any] = {'run': run.key, 'scene': run.scene, 'point': run.point,
                           'variant': run.variant, 'varied': campaign.varied[run.point],
                           'campaign_seed': campaign.seed}
    row.update(campaign.points[run.point])
    try:
        experiment = campaign.experiment(run)
        row.update(drive_seed=experiment.drive.seed, controller=experiment.law.controller)
        result = simulate(experiment)
        metrics = compute_metrics(result.trace, result.obstacles,
                                  omega_max=experiment.controller.omega_wheel_max,
                                  true_pose=result.true_pose, truth=result.truth.as_dict())
        converged, ends_in_gamma, deadlocked = window_flags(result, metrics)
        row.update({k: metrics[k] for k in ROW_METRICS})
        row.update(obstacles=len(result.obstacles), converged_in_window=converged,
                   ends_in_gamma=ends_in_gamma, deadlocked=deadlocked,
                   saddle_events=len(result.saddle_events), frames_lost=result.frames_lost,
                   scene_issues=len(result.issues))
    except Exception as err:  # a run that fails is a row, not the end of the campaign
        row['error'] = f'{type(err).__name__}: {err}'
    row['wall_s'] = round(time.perf_counter() - t0, 4)
    return row


def failed(campaign: Campaign, row: Mapping[str, Any]) -> bool:
    """Test whether a row is a failure under the campaign's ``failure_when``."""
    if row.get('error'):
        return True
    kinds = campaign.failure_when
    return bool(('collision' in kinds and (row.get('collisions') or 0) > 0)
                or ('not_converged' in kinds and not row.get('converged_in_window'))
                or ('deadlock' in kinds and row.get('deadlocked')))


# -- execution -------------------------------------------------------------------------------
def _ignore_sigint() -> None:
    """Leave Ctrl-C to the parent, which stops the pool (in pool workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _local(campaign: Campaign, runs: Sequence[Run], workers: int) -> Iterator[Dict[str, Any]]:
    context = multiprocessing.get_context('spawn')
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_sigint)
    finished = False
    try:
        # The workers start while submitting. Ignoring SIGINT meanwhile makes them ignore
        # it from birth (a Ctrl-C reaches the whole process group, and a worker still
        # importing would die of it and break the pool). The parent stops them.
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            futures = [pool.submit(run_one, campaign, run) for run in runs]
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        for future in as_completed(futures):
            yield future.result()
        finished = True
    finally:
        # cancel_futures, not Future.cancel: cancelled futures can hang 3.11's shutdown
        pool.shutdown(wait=True, cancel_futures=not finished)


def _dask(campaign: Campaign, runs: Sequence[Run], scheduler: Any) -> Iterator[Dict[str, Any]]:
    from distributed import as_completed as completed
    from distributed import Client

    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler) if own else scheduler
    except (OSError, TimeoutError, ValueError) as err:
        raise CampaignError(f'cannot reach the Dask scheduler at {scheduler}: {err}') from err
    futures = []
    try:
        shared = client.scatter(campaign, broadcast=True)
        futures = client.map(run_one, [shared] * len(runs), list(runs), pure=False)
        for future in completed(futures):
            yield future.result()
    finally:
        if futures:
            client.cancel(futures)
        if own:
            client.close()


def execute(campaign: Campaign, runs: Sequence[Run], workers: Optional[int] = None,
            scheduler: Any = None) -> Iterator[Dict[str, Any]]:
    """Yield the row of every run as it finishes (in any order).

    ``scheduler``: a Dask scheduler address or ``distributed.Client``; otherwise
    ``workers`` local processes (default: every core; 1 runs in this process).
    """
    if not runs:
        return iter(())
    if scheduler is not None:
        return _dask(campaign, runs, scheduler)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise CampaignError(f'workers must be >= 1, got {workers}')
    if workers == 1:
        return (run_one(campaign, run) for run in runs)
    return _local(campaign, runs, min(workers, len(runs)))


# -- results file ----------------------------------------------------------------------------
def _cell(value: Any) -> str:
    if value is None:
        return ''
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    if isinstance(value, (bool, np.bool_)):
        return 'True' if value else 'False'
    if isinstance(value, np.integer):
        return str(int(value))
    if isinstance(value, np.floating):
        return repr(float(value))
    if isinstance(value, float):
        return repr(value)
    return str(value)


_INT = re.compile(r'-?\d+')


def parse_cell(column: str, text: str) -> Any:
    """Read a results.csv cell back into the value written (floats exactly)."""
    if column in _STRING_COLUMNS:
        return text
    if text == '':
        return None
    if text in ('True', 'False'):
        return text == 'True'
    if _INT.fullmatch(text):
        return int(text)
    if text.startswith('['):
        return json.loads(text)
    try:
        return float(text)
    except ValueError:
        return text


class ResultsFile:
    """DIR/results.csv: a header, then one row per finished run, flushed as written."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path = Path(path)
        self.columns = tuple(columns)

    def read(self) -> List[Dict[str, Any]]:
        """Return the rows written so far; a partial last line (a kill) is cut off."""
        if not self.path.exists():
            return []
        text = self.path.read_text(encoding='utf-8')
        if text and not text.endswith('\n'):
            text = text[:text.rfind('\n') + 1]
            with open(self.path, 'r+', encoding='utf-8') as f:
                f.truncate(len(text.encode('utf-8')))
        lines = list(csv.reader(io.StringIO(text)))
        if not lines:
            return []
        if tuple(lines[0]) != self.columns:
            raise CampaignError(f'{self.path}: written with other columns (another version '
                                'of the campaign or of the code); give --overwrite')
        return [{c: parse_cell(c, v) for c, v in zip(self.columns, line)}
                for line in lines[1:] if len(line) == len(self.columns)]

    def append(self, rows: Sequence[Mapping[str, Any]]) -> None:
        """Append rows (the header first, for a new file) and flush."""
        new = not self.path.exists() or self.path.stat().st_size == 0
        with open(self.path, 'a', encoding='utf-8', newline='') as f:
            writer = csv.writer(f, lineterminator='\n')
            if new:
                writer.writerow(self.columns)
            for row in rows:
                writer.writerow([_cell(row.get(c)) for c in self.columns])
            f.flush()


# -- a campaign into a folder ----------------------------------------------------------------
@dataclass
class CampaignResult:
    """What run_campaign did: every row of the campaign's runs, and how it ended."""

    campaign: Campaign
    out: Path
    rows: List[Dict[str, Any]]
    total: int
    resumed: int
    complete: bool
    wall_s: float
    workers: Optional[int]
    scheduler: Optional[str]
    summary: Dict[str, Any] = field(default_factory=dict)   # set by the report


def prepare_folder(out: Path, campaign: Campaign, overwrite: bool) -> bool:
    """Make ``out`` ready for the campaign; return True when it resumes one there.

    A folder holding the same campaign (``Campaign.identity``) resumes; with
    ``overwrite`` the campaign outputs are removed first. Any other non-empty folder is
    refused (CampaignError) without ``overwrite``.
    """
    out = Path(out)
    marker = out / 'campaign.json'
    if out.exists() and not out.is_dir():
        raise CampaignError(f'{out} is a file, not a folder')
    if out.exists() and any(out.iterdir()):
        if overwrite:
            for name in OUTPUTS:
                target = out / name
                if target.is_dir():
                    shutil.rmtree(target)
                elif target.exists():
                    target.unlink()
        else:
            same = False
            if marker.exists():
                try:
                    same = json.loads(marker.read_text())['identity'] == campaign.identity()
                except (ValueError, KeyError):
                    same = False
            if not same:
                what = 'another campaign' if marker.exists() else 'files of something else'
                raise CampaignError(f'{out} holds {what}; give --overwrite to replace it, '
                                    'or another --out')
            return True
    out.mkdir(parents=True, exist_ok=True)
    marker.write_text(json.dumps({'name': campaign.name, 'identity': campaign.identity()},
                                 indent=1) + '\n')
    return False


SeedWriter = Callable[[Path, Experiment, str, str], Any]


def run_campaign(campaign: Campaign, out: Path, workers: Optional[int] = None,
                 scheduler: Any = None, overwrite: bool = False,
                 write_seed: Optional[SeedWriter] = None, spec_text: Optional[str] = None,
                 progress: Optional[Callable[[int, int], None]] = None,
                 batch: int = 1) -> CampaignResult:
    """Run the campaign's runs not yet in ``out``/results.csv, appending each row.

    ``write_seed(path, experiment, description, comment)`` writes the experiment file of
    each failure (``config.params_file.write_experiment``) to
    ``out``/seeds/RUN.yaml, which ``vfo_avoid simulate`` replays with the same metrics.
    ``progress(done, total)`` follows the runs (first called with the runs already
    there). ``batch`` rows are written at a time (1: each as it arrives). A
    KeyboardInterrupt stops the runs; what finished is kept (``complete`` False) and a
    re-run resumes.
    """
    out = Path(out)
    if workers is not None and workers < 1:
        raise CampaignError(f'workers must be >= 1, got {workers}')
    prepare_folder(out, campaign, overwrite)
    if spec_text is not None:
        (out / 'campaign.yaml').write_text(spec_text, encoding='utf-8')
    results = ResultsFile(out / 'results.csv', campaign.columns())
    runs = campaign.runs()
    wanted = {run.key for run in runs}
    done = {row['run']: row for row in results.read() if row['run'] in wanted}
    todo = [run for run in runs if run.key not in done]
    by_id = {run.key: run for run in todo}
    rows = dict(done)
    pending: List[Dict[str, Any]] = []
    t0 = time.perf_counter()
    complete = False
    if progress is not None:
        progress(len(rows), len(runs))
    stream = execute(campaign, todo, workers, scheduler)
    try:
        for row in stream:
            row['failed'] = failed(campaign, row)
            if row['failed'] and write_seed is not None:
                row['seed_file'] = _write_seed(campaign, by_id[row['run']], row, out,
                                               write_seed)
            pending.append(row)
            rows[row['run']] = row
            if len(pending) >= batch:
                results.append(pending)
                pending = []
            if progress is not None:
                progress(len(rows), len(runs))
        complete = True
    except KeyboardInterrupt:
        complete = False
    finally:
        if pending:
            results.append(pending)
        close = getattr(stream, 'close', None)
        if close is not None:
            close()
    order = {run.key: i for i, run in enumerate(runs)}
    return CampaignResult(campaign, out, sorted(rows.values(), key=lambda r: order[r['run']]),
                          len(runs), len(done), complete and len(rows) == len(runs),
                          time.perf_counter() - t0,
                          None if scheduler is not None else
                          (os.cpu_count() or 1) if workers is None else workers,
                          None if scheduler is None else str(getattr(
                              scheduler, 'scheduler', scheduler)))


def _write_seed(campaign: Campaign, run: Run, row: Mapping[str, Any], out: Path,
                write_seed: SeedWriter) -> str:
    relative = Path('seeds') / f'{run.key}.yaml'
    try:
        experiment = campaign.experiment(run)
    except ValueError:   # the run's own error: there is no experiment to write
        return ''
    kinds = campaign.failure_when
    why = ', '.join(what for what, bad in (
        ('error', row.get('error')),
        ('collisions', 'collision' in kinds and (row.get('collisions') or 0) > 0),
        ('not converged', 'not_converged' in kinds and not row.get('converged_in_window')),
        ('deadlocked', 'deadlock' in kinds and row.get('deadlocked'))) if bad)
    comment = (f'Failure of campaign {campaign.name}, run {run.key} (scene {run.scene}, seed '
               f'{campaign.seed}, point {campaign.point_label(run.point) or "-"}, variant '
               f'{run.variant}): {why}.\nReplay, in the campaign folder: '
               f'vfo_avoid simulate {relative} --out DIR (the same metrics as results.csv)')
    write_seed(out / relative, experiment, f'{campaign.name} {run.key}', comment)
    return str(relative)
