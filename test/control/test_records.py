"""Every NamedTuple made by control.records.record is whole: all its fields, as its class makes.

``record`` does not count the fields it is given, so each place that uses it is run
here, on each of its branches, and its result compared with the class's own.
"""

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.apf import apf_terms, Obstacles
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.freeze import ReferenceSchedule
from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.control.references import Line, Lissajous, SampledReference
from vfo_avoid_ros.control.vfo import vfo_law

OBSTACLE = Obstacles.from_array(np.array([[0.48, -0.3, 0.1, 0.3]]))


def assert_whole(value: tuple) -> None:
    cls = type(value)
    assert len(value) == len(cls._fields), cls.__name__
    assert value == cls(*value)


def test_record_is_the_class_call():
    sample = Line().sample(1.0)
    made = record(type(sample), tuple(sample))
    assert type(made) is type(sample) and made == sample


@pytest.mark.parametrize('reference', [
    Lissajous(duration=10.0), Line(duration=10.0),
    SampledReference([0.0, 1.0, 2.0, 3.0], [0.0, 0.1, 0.3, 0.6], [0.0, 0.2, 0.1, 0.0],
                     [0.0, 0.5, 0.2, -0.3])])
def test_reference_samples_are_whole(reference):
    for t in (-1.0, 0.5, 1.5, 20.0):
        assert_whole(reference.sample(t))


def test_apf_terms_and_the_law_are_whole():
    apf = apf_terms(0.70, -0.45, OBSTACLE)
    assert apf.in_gamma
    assert_whole(apf)
    law = vfo_law(0.70, -0.45, 2.0, Line().sample(1.0), apf, 2.0, 1.0, None)
    assert_whole(law)


@pytest.mark.parametrize('in_gamma', [False, True])
def test_scheduled_samples_are_whole(in_gamma):
    schedule = ReferenceSchedule(Lissajous(), 0.0, 'jump')
    for t in (0.0, 0.1, 0.2):
        assert_whole(schedule(t, in_gamma))


def test_a_control_output_is_whole():
    controller = VfoController(ControllerParams())
    controller.set_reference(Lissajous())
    controller.set_obstacles(OBSTACLE)
    for t in (0.0, 1 / 45):
        out = controller.step(t, 0.70, -0.45, 2.0)
        assert_whole(out)
        assert not out.stopped and out.reason_text == ''
