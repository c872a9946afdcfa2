"""A campaign file, parsed and validated: its scenes, sweep points, variants and runs.

``load_campaign`` reads the file (and the experiment its ``base`` names) and
``parse_campaign`` checks every key; a Campaign lists its runs and builds the experiment
of each. The file's layout is described in ``evaluation.campaign``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import itertools
import json
import math
from pathlib import Path
import re
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.limits import MAX_POINTS, MAX_RUNS, MAX_SCENES
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.evaluation.campaign.failure import FAILURE_KINDS
from vfo_avoid_ros.evaluation.campaign.results import columns
from vfo_avoid_ros.evaluation.campaign.values import (
    apply_values,
    CampaignError,
    check_name,
    DEFAULTS,
    value_text,
    Values,
)
from vfo_avoid_ros.evaluation.moving_scenes import draw_scene, moving_experiment, MovingScene
from vfo_avoid_ros.evaluation.random_scenes import crossing_experiment, scene_experiment
import yaml

GENERATORS: Dict[str, Tuple[str, ...]] = {
    'random': ('max_obstacles', 'duration', 'start_outside_d', 'reference_duration',
               'reference_ramp'),
    'crossing': ('max_obstacles', 'duration', 'reference_duration', 'reference_ramp'),
    'file': (),
    'moving': ('motion', 'robot_speed', 'obstacle_speed', 'delay', 'zone_width'),
}
#: the ranges of the moving generator, [low, high]
MOVING_RANGES = ('robot_speed', 'obstacle_speed', 'delay', 'zone_width')
GENERATOR_DEFAULTS: Dict[str, Dict[str, Any]] = {
    'random': {'max_obstacles': 10, 'duration': 60.0, 'start_outside_d': False,
               'reference_duration': math.inf, 'reference_ramp': 0.0},
    'crossing': {'max_obstacles': 3, 'duration': 40.0, 'reference_duration': math.inf,
                 'reference_ramp': 0.0},
    'file': {},
    'moving': {'motion': 'crossing', 'robot_speed': [0.1, 0.3], 'obstacle_speed': [0.05, 0.3],
               'delay': [0.0, 0.0], 'zone_width': [0.2, 0.2]},
}
SWEEP_MODES = ('grid', 'each', 'random')

DISTRIBUTIONS = ('uniform', 'log_uniform', 'integers', 'choice')
TOP_KEYS = ('description', 'seed', 'scenes', 'base', 'scene', 'set', 'sweep', 'variants',
            'failure_when')
#: the variant of a campaign without ``variants``
BASE_VARIANT = 'base'
_LABEL = re.compile(r'[A-Za-z0-9_.+-]+')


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
                                    args['duration'], args['start_outside_d'],
                                    args['reference_duration'], args['reference_ramp'])
        if self.generator == 'moving':
            return moving_experiment(self.base, args['motion'], self.moving_scene(index))
        if self.generator == 'crossing':
            return crossing_experiment(self.seed, index, self.base, args['max_obstacles'],
                                       args['duration'], args['reference_duration'],
                                       args['reference_ramp'])
        rng = np.random.default_rng([self.seed, index])
        return dataclasses.replace(self.base, drive=dataclasses.replace(
            self.base.drive, seed=int(rng.integers(2**31))))

    def moving_scene(self, index: int) -> MovingScene:
        """Return what the moving generator draws for scene ``index``."""
        args = self.generator_args
        return draw_scene(self.seed, index, *(args[k] for k in MOVING_RANGES))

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
        return ', '.join(f'{short[k]}={value_text(v)}' for k, v in values.items())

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
        return columns(self.parameters)


def _mapping(value: Any, where: str) -> Dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise CampaignError(f'{where}: expected a mapping, got {value!r}')
    return dict(value)


def _integer(value: Any, where: str, low: int, high: Optional[int] = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise CampaignError(f'{where}: expected an integer >= {low}, got {value!r}')
    if high is not None and value > high:
        raise CampaignError(f'{where}: at most {high:,}, got {value:,}')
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
    if 'reference_duration' in args:
        d = args['reference_duration']
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not 0 < d:
            raise CampaignError(f'{where}: scene.reference_duration must be a number > 0 '
                                f'(.inf: periodic), got {d!r}')
        args['reference_duration'] = float(d)
    if 'reference_ramp' in args:
        _ramp(args, where)
    if 'start_outside_d' in args and not isinstance(args['start_outside_d'], bool):
        raise CampaignError(f'{where}: scene.start_outside_d must be true or false')
    if generator == 'moving':
        if args['motion'] not in ('crossing', 'head_on'):
            raise CampaignError(f'{where}: scene.motion must be crossing or head_on, got '
                                f"{args['motion']!r}")
        for key in MOVING_RANGES:
            v = args[key]
            if (not isinstance(v, list) or len(v) != 2 or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
                    or not 0 <= v[0] <= v[1] < math.inf):
                raise CampaignError(f'{where}: scene.{key} must be [low, high] with '
                                    f'0 <= low <= high, got {v!r}')
    return generator, args


def _ramp(args: Values, where: str) -> None:
    """Check scene.reference_ramp: a number in [0, reference_duration] (0: none)."""
    ramp, duration = args['reference_ramp'], args['reference_duration']
    if isinstance(ramp, bool) or not isinstance(ramp, (int, float)) or not 0 <= ramp < math.inf:
        raise CampaignError(f'{where}: scene.reference_ramp must be a number >= 0 (0: the '
                            f'reference stops at once), got {ramp!r}')
    if ramp > 0 and not ramp <= duration < math.inf:
        raise CampaignError(f'{where}: scene.reference_ramp {ramp!r} needs a finite '
                            f'reference_duration at least as long, got {duration!r}')
    args['reference_ramp'] = float(ramp)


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
        count = _integer(samples, f'{where}: sweep.samples', 1, MAX_POINTS) if params else 1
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
        size = math.prod(len(params[n]) for n in names) if mode == 'grid' else sum(
            len(params[n]) for n in names)
        if size > MAX_POINTS:   # counted before any point is made
            raise CampaignError(f'{where}: sweep: {size:,} points, at most {MAX_POINTS:,}: '
                                'sweep fewer values or use mode random with samples')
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
    scenes = _integer(doc['scenes'], f'{where}: scenes', 1, MAX_SCENES)
    seed = _integer(doc.get('seed', 1), f'{where}: seed', 0)
    description = doc.get('description') or ''
    if not isinstance(description, str):
        raise CampaignError(f'{where}: description must be text')
    if doc.get('base') is not None and base is None:
        raise CampaignError(f'{where}: base: {doc["base"]!r} was not loaded')
    generator, args = _scene_args(doc, where)
    if generator in ('file', 'moving') and base is None:
        raise CampaignError(f'{where}: scene.generator {generator} needs base: an experiment '
                            'file')
    check = base if base is not None else DEFAULTS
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
    runs = scenes * len(points) * max(1, len(variants))
    if runs > MAX_RUNS:
        raise CampaignError(f'{where}: {scenes:,} scenes x {len(points):,} sweep points x '
                            f'{max(1, len(variants))} variants = {runs:,} runs, at most '
                            f'{MAX_RUNS:,}')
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


def load_campaign(path: Path, scenes: Optional[int] = None) -> Campaign:
    """Read and validate a campaign file; ``scenes`` overrides its scene count.

    Its ``base`` (a path relative to the file) is read with ``load_experiment``.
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
