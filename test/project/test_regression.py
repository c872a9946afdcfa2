"""Behaviour pinned bit for bit: the traces recorded by test/regression_traces.py."""

from __future__ import annotations

from conftest import next_domain_id
import numpy as np
import pytest
import regression_traces as rt

STORED = rt.load()


def _assert_identical(prefix: str, trace: dict) -> None:
    keys = [k for k in STORED if k.startswith(prefix)]
    assert keys, f'no stored arrays under {prefix}'
    for key in keys:
        name = key[len(prefix):]
        assert name in trace, f'{name} missing from the new trace'
        np.testing.assert_array_equal(trace[name], STORED[key], err_msg=key, strict=True)


@pytest.mark.parametrize('name', rt.OFFLINE)
def test_offline_trace_is_bit_identical(name: str) -> None:
    _assert_identical(f'offline/{name}/', rt.offline_trace(name))


@pytest.mark.parametrize('name', rt.LOCKSTEP)
def test_lockstep_trace_is_bit_identical(name: str) -> None:
    pytest.importorskip('rclpy')
    _assert_identical(f'lockstep/{name}/', rt.lockstep_trace(name, next_domain_id()))
