"""The state topics' codec: a record survives its JSON text, and every malformed
message is refused with the field named (never a crash in the node that reads it)."""
import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgb_core.state import InjectionState, SensorReadiness, StateError, decode, encode


def test_records_round_trip_and_the_defaults_are_the_safe_state():
    a = InjectionState(lifecycle='active', strategy='e', held_by='supervisor_node', last_command='b',
                       last_result='refused', last_reason='held by supervisor_node', last_command_time=1.7e9,
                       refused=3)
    assert decode(encode(a), InjectionState) == a and not a.safe
    assert InjectionState().safe and InjectionState(lifecycle='inactive', strategy='e').safe
    assert not InjectionState(lifecycle='active', strategy='none', test_orifice=2, test_voltage=60.0).safe
    r = SensorReadiness(backend='twin', up_to_date=False, prefetched=False, prefetch_to_rpm=12000.0, points_pending=7)
    assert decode(encode(r), SensorReadiness) == r
    assert decode('{"backend": "twin", "prefetch_to_rpm": 12000}', SensorReadiness).prefetch_to_rpm == 12000.0
    assert list(json.loads(encode(r))) == ['backend', 'up_to_date', 'prefetched', 'prefetch_to_rpm', 'points_pending']


@pytest.mark.parametrize('text, kind, message', [
    ('not json', InjectionState, 'not JSON'),
    ('[1, 2]', InjectionState, 'a JSON list'),
    ('{"strategy": 5}', InjectionState, 'strategy: str expected, got int'),
    ('{"lifecycle": "flying"}', InjectionState, 'lifecycle: one of'),
    ('{"last_result": "maybe"}', InjectionState, 'last_result'),
    ('{"test_orifice": 7}', InjectionState, 'test_orifice 0..4'),
    ('{"bogus": 1}', InjectionState, 'unknown field(s) bogus'),
    ('{"up_to_date": "yes"}', SensorReadiness, 'up_to_date: bool expected'),
    ('{"up_to_date": 1}', SensorReadiness, 'up_to_date: bool expected, got int'),
    ('{"points_pending": true}', SensorReadiness, 'points_pending: int expected, got bool'),
    ('{"prefetch_to_rpm": -5.0}', SensorReadiness, '>= 0'),
    ('{"prefetch_to_rpm": NaN}', SensorReadiness, 'float expected'),
])
def test_malformed_messages_are_refused_naming_the_problem(text, kind, message):
    with pytest.raises(StateError, match=message.replace('(', r'\(').replace(')', r'\)')):
        decode(text, kind)


@given(st.text(max_size=300))
def test_any_text_decodes_or_is_refused(text):
    try:
        s = decode(text, InjectionState)
    except StateError:
        return
    assert isinstance(s, InjectionState) and len(s.last_command) <= 200
