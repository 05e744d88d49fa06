"""Property-based tests of the command grammar (hypothesis): any text either resolves
to per-orifice pressures inside [ambient, supply] or is refused with StrategyError,
never anything else; every well-formed command resolves to exactly the pressures
it names; what a refusal says is bounded whatever the input's size."""
import math

from hypothesis import given, settings
from hypothesis import strategies as st

from hgb_core.strategy import AMBIENT_PA, PAPER_STRATEGIES, PATTERNS, StrategyError, resolve
from hgb_injection.actuator import Injection, PiezoMap

SUPPLY = 851325.0
pressure = st.floats(min_value=AMBIENT_PA, max_value=SUPPLY, allow_nan=False)
any_number = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12))
words = st.sampled_from(sorted(set(PATTERNS) | set(PAPER_STRATEGIES) | {'custom', 'ALL', ' b ', 'E', ''}))


@st.composite
def commands(draw):
    """Texts near the grammar: names, separators and numbers of any kind, or noise."""
    kind = draw(st.integers(0, 3))
    if kind == 0:
        return draw(st.text(max_size=300))
    name = draw(words)
    if kind == 1:
        return name
    nums = draw(st.lists(any_number, min_size=0, max_size=6))
    sep = draw(st.sampled_from([',', ';', ', ', '']))
    return f'{name}@' + sep.join(str(v) for v in nums)


@settings(max_examples=600, deadline=None)
@given(commands())
def test_any_text_resolves_within_limits_or_is_refused(spec):
    try:
        s = resolve(spec, AMBIENT_PA, SUPPLY)
    except StrategyError as exc:
        assert 0 < len(str(exc)) <= 300
        return
    assert len(s.pressures) == 4
    assert all(math.isfinite(p) and AMBIENT_PA - 1e-6 <= p <= SUPPLY + 1e-6 for p in s.pressures)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(['all', 'vertical', 'horizontal']), pressure)
def test_pattern_commands_feed_exactly_their_orifices(pattern, p):
    s = resolve(f'{pattern}@{p!r}', AMBIENT_PA, SUPPLY)
    for fed, got in zip(PATTERNS[pattern], s.pressures):
        assert got == (p if fed else AMBIENT_PA)


@settings(max_examples=300, deadline=None)
@given(st.lists(pressure, min_size=4, max_size=4))
def test_custom_is_exact(ps):
    assert resolve('custom@' + ','.join(repr(v) for v in ps), AMBIENT_PA, SUPPLY).pressures == tuple(ps)


@settings(max_examples=200, deadline=None)
@given(st.lists(commands(), min_size=1, max_size=20), st.floats(0.001, 1.0))
def test_setpoints_never_leave_their_limits(specs, dt):
    """Whatever sequence of commands arrives, the driven setpoints and voltages stay in range."""
    inj = Injection(PiezoMap([AMBIENT_PA, SUPPLY], [0.0, 120.0]), SUPPLY)
    for spec in specs:
        try:
            inj.request(spec)
        except StrategyError:
            pass
        sp = inj.step(dt)
        assert all(AMBIENT_PA - 1e-6 <= p <= SUPPLY + 1e-6 for p in sp)
        assert all(0.0 <= v <= 120.0 for v in inj.voltages())


def test_upper_case_names_are_refused_with_the_name_meant():
    """'B' was once taken as b without a word: a strategy named in the wrong case is refused,
    naming the lower-case one; an unknown name is still "unknown"."""
    import pytest
    for spec, meant in (('B', 'b'), (' E ', 'e'), ('ALL@400000', 'all'), ('Custom@1,2,3,4', 'custom')):
        with pytest.raises(StrategyError, match=f"lower case \\(did you mean '{meant}'\\?\\)"):
            resolve(spec, AMBIENT_PA, SUPPLY)
    with pytest.raises(StrategyError, match='unknown strategy'):
        resolve('SPIRAL', AMBIENT_PA, SUPPLY)
    assert resolve(' b ', AMBIENT_PA, SUPPLY).pressures == resolve('b', AMBIENT_PA, SUPPLY).pressures
