"""The operator's controls without ROS or a browser: what they send, what they refuse and
why, what they log; the page read-only without them; legends that match their points."""
import numpy as np

from hgb_dashboard.controls import ANSWER_S, LOG_LENGTH, OPERATOR_ENCLAVE, STRATEGIES, Controls, enclave_refusal
from hgb_dashboard.state import DashboardState


def test_enclave_refusal_allows_the_operator_enclave_only_and_refuses_an_ambiguous_name():
    me = ('dashboard_node', '/')
    assert enclave_refusal(*me, [('dashboard_node', '/', OPERATOR_ENCLAVE), ('sensor_node', '/', '/')]) is None
    assert 'not /hgb/operator' in enclave_refusal(*me, [('dashboard_node', '/', '/')])
    assert 'not /hgb/operator' in enclave_refusal(*me, [('dashboard_node', '/', '/hgb/dashboard_node')])
    two = enclave_refusal(*me, [('dashboard_node', '/', OPERATOR_ENCLAVE), ('dashboard_node', '/', '/')])
    assert two and '2 nodes are named /dashboard_node' in two
    assert 'not in the graph' in enclave_refusal(*me, [('dashboard_node', '/rig', OPERATOR_ENCLAVE)])
    assert enclave_refusal('dashboard_node', '/rig', [('dashboard_node', '/rig', OPERATOR_ENCLAVE)]) is None


class Rig:
    """What the controls drive, recorded: commands sent, speed requests, log lines."""

    def __init__(self, refusal=None, backend='twin'):
        self.sent, self.asked, self.lines = [], [], []
        self.why, self.backend, self.t, self.listening = refusal, backend, 1000.0, True

    def publish(self, spec: str) -> bool:
        if self.listening:
            self.sent.append(spec)
        return self.listening

    def controls(self) -> Controls:
        return Controls(self.publish, lambda rpm, done: self.asked.append((rpm, done)), lambda: self.why,
                        lambda: self.backend, self.lines.append, clock=lambda: self.t)


def test_a_strategy_is_sent_once_checked_and_logged_with_its_session():
    rig = Rig()
    c = rig.controls()
    assert set(STRATEGIES) == {'none', 'a', 'b', 'c', 'd', 'e'}
    assert 'strategy e: sent' in c.strategy('e', 'S1')
    assert rig.sent == ['e']
    assert len(rig.lines) == 1 and 'session S1' in rig.lines[0] and "'e'" in rig.lines[0]
    for bad in ('ee', 'B', 'all@900000', ''):                       # not a preset of the page's: nothing sent
        assert 'refused' in c.strategy(bad, 'S1'), bad
    assert rig.sent == ['e'] and len(rig.lines) == 5
    rig.why = 'runs under the enclave /'
    assert 'refused (runs under the enclave /)' in c.strategy('b', 'S2')
    assert rig.sent == ['e']
    rig.why, rig.listening = None, False                              # no injection_node: not said to be sent
    assert 'nothing subscribes' in c.strategy('b', 'S2') and rig.sent == ['e']
    assert [h['result'] for h in c.history] == ['sent'] + ['refused'] * 6


def test_a_speed_goes_to_a_simulated_rig_only_and_its_answer_is_shown():
    rig = Rig()
    c = rig.controls()
    assert 'asked sensor_node' in c.speed(5000, 'S1')
    (rpm, done), = rig.asked
    assert rpm == 5000.0
    assert 'still unanswered' in c.speed(6000, 'S1') and len(rig.asked) == 1     # one request at a time
    done(True, '')
    assert 'accepted' in c.poll() and c.history[0]['result'] == 'accepted'
    c.speed(45000, 'S1')
    rig.asked[-1][1](False, 'parameter sim.speed_rpm out of range')
    assert 'refused (parameter sim.speed_rpm out of range)' in c.poll()
    for bad in (-1, float('nan'), 'fast', None):
        assert 'a speed is a number of rpm >= 0' in c.speed(bad, 'S1'), bad
    assert len(rig.asked) == 2
    no_service = Controls(rig.publish, lambda rpm, done: done(False, 'sensor_node\'s parameter service is not there'),
                          lambda: None, lambda: 'twin', rig.lines.append)
    assert 'parameter service is not there' in no_service.speed(4000, 'S1')     # an answer at once is shown
    rig.backend = 'daqmx'                                             # the rig: the drive sets the speed
    assert 'simulated rig only' in c.speed(4000, 'S1') and len(rig.asked) == 2
    rig.backend = ''
    assert 'not known yet' in c.speed(4000, 'S1')
    # an unanswered request is said to be, and does not block the next one for ever
    rig.backend = 'table'
    c.speed(3000, 'S1')
    rig.t += ANSWER_S + 0.1
    assert 'no answer' in c.poll()
    assert 'asked' in c.speed(3500, 'S1') and len(rig.asked) == 4
    for _ in range(2 * LOG_LENGTH):
        c.strategy('a', 'S1')
    s = c.summary()
    assert s['enabled'] and s['refusal'] is None and len(s['log']) == LOG_LENGTH


def _page(controls=None):
    from bokeh.document import Document

    from hgb_dashboard.page import Page, Shared
    st = DashboardState(fs_max=10000.0)
    doc = Document()
    return Page(doc, st, Shared(st, lambda: 0.0), 1e-5, clock=lambda: 0.0, controls=controls), doc, st


def test_the_page_is_read_only_without_controls_and_disables_them_when_refused():
    from bokeh.models import Button, NumericInput, Select
    _, doc, _ = _page()
    assert not list(doc.select({'type': Button})) + list(doc.select({'type': Select})) + \
        list(doc.select({'type': NumericInput}))
    rig = Rig(refusal='runs under the enclave /')
    page, doc, _ = _page(rig.controls())
    buttons = {b.name: b for b in doc.select({'type': Button})}
    assert set(buttons) == {'send_strategy', 'set_speed'} and all(b.disabled for b in buttons.values())
    assert 'Operator controls off' in doc.select_one({'name': 'operator_status'}).text
    rig.why = None
    for _ in range(4):
        page.update()
    assert not any(b.disabled for b in buttons.values())
    doc.select_one({'name': 'strategy_select'}).value = 'c'
    buttons['send_strategy']._trigger_event(_click(buttons['send_strategy']))
    assert rig.sent == ['c'] and 'strategy c: sent' in doc.select_one({'name': 'operator_status'}).text


def _click(button):
    from bokeh.events import ButtonClick
    return ButtonClick(button)


def test_each_legend_entry_has_the_colour_of_its_points():
    """Campbell and damping: forward and backward points of the model and of the
    identification each under their own legend entry, in their whirl's colour."""
    from hgb_dashboard.render import WHIRL_COLOUR
    page, doc, st = _page()
    rows = np.array([[t, 4000.0, f, 0.5, z, 0.002, w] for t, f, z, w in
                     ((1.0, 110.0, 0.09, -1), (1.0, 137.0, 0.05, 1), (2.0, 111.0, 0.09, -1), (2.0, 136.0, 0.05, 1))])
    page._history(rows, rows)
    for plot in ('campbell_plot', 'damping_plot'):
        fig = doc.select_one({'name': plot})
        seen = set()
        for item, r in ((i, r) for i in fig.legend[0].items for r in i.renderers):
            data = r.data_source.data
            if 'label' not in data:                          # the 1x and 2x lines: one fixed colour each
                assert isinstance(r.glyph.line_color, str)
                continue
            assert getattr(item.label, 'field', None) == 'label', item.label     # grouped by the label column
            for label in set(data['label']):
                colours = {c for c, lab in zip(data['colour'], data['label']) if lab == label}
                assert colours == {WHIRL_COLOUR[1 if label.endswith('forward') else -1]}, (plot, label, colours)
                seen.add(label)
        assert seen == {'identified forward', 'identified backward', 'model forward', 'model backward'}, seen


def test_whirl_legend_names_each_direction():
    from hgb_dashboard.render import WHIRL_COLOUR, whirl_legend
    out = whirl_legend([1, -1, 1.0], 'model')
    assert out['label'] == ['model forward', 'model backward', 'model forward']
    assert out['colour'] == [WHIRL_COLOUR[1], WHIRL_COLOUR[-1], WHIRL_COLOUR[1]]
