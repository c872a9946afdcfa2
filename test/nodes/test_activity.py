"""nodes.activity: what the controller did between two commands, for a stall's log line."""

from __future__ import annotations

import gc

import pytest
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog


def test_time_is_counted_per_activity_until_reset_and_the_rest_is_outside_the_node():
    log = ActivityLog()
    log.add(Activity.STEP, 0.0002)
    log.add(Activity.STEP, 0.0003)
    log.add(Activity.INPUT_SWAP, 0.25)
    with log.doing(Activity.MARKERS):
        pass
    spent = log.spent()
    assert spent[Activity.STEP] == pytest.approx(0.0005)
    assert set(spent) == {Activity.STEP, Activity.INPUT_SWAP, Activity.MARKERS}
    text = log.describe(0.34)
    assert text.startswith('input swap 250.0 ms, ')   # the largest first
    assert 'step 0.5 ms' in text and text.endswith('outside the node code 89.5 ms')
    log.reset()
    assert log.spent() == {} and log.describe(0.1) == 'outside the node code 100.0 ms'


def test_garbage_collections_are_counted_while_watched():
    log = ActivityLog()
    log.watch_gc()
    try:
        gc.collect()
        assert log.spent()[Activity.GC] >= 0.0
    finally:
        log.unwatch_gc()
    log.reset()
    gc.collect()
    assert Activity.GC not in log.spent()
