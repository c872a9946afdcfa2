"""Campaign values: ``section.key`` names of an experiment's parameters, checked and applied.

The sections are those of an experiment file (``config.params_file``): ``vfo_controller``,
``mtv3_emulator``, ``scenario``, ``law`` and ``experiment`` (its ``duration``). Each value
is converted and checked as the experiment files are (``config.schema``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Any, Dict, Mapping

from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.config.schema import coerce, validate

#: experiment-file section -> attribute of Experiment ('' : the experiment itself)
SECTIONS: Dict[str, str] = {'vfo_controller': 'controller', 'mtv3_emulator': 'drive',
                            'scenario': 'scenario', 'law': 'law', 'experiment': ''}

Values = Dict[str, Any]
#: the experiment of a campaign without ``base``: every parameter at its default
DEFAULTS = Experiment(ControllerParams(), DriveParams(), ScenarioParams())


class CampaignError(ValueError):
    """A campaign file that cannot run, or an output folder that holds another campaign."""


def value_text(value: Any) -> str:
    """Return a value as a label shows it (floats in %g)."""
    return f'{value:g}' if isinstance(value, float) else str(value)


def _section_fields(section: str) -> Dict[str, dataclasses.Field]:
    """Return the fields a section's keys name (``experiment``: its duration)."""
    attr = SECTIONS[section]
    if not attr:
        return {f.name: f for f in dataclasses.fields(Experiment) if f.name == 'duration'}
    return {f.name: f for f in dataclasses.fields(getattr(DEFAULTS, attr))}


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
