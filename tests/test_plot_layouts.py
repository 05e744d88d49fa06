"""The shipped plotting layouts (docs/foxglove/hgb.json, docs/plotjuggler/hgb.xml) are what
docs/gen_plot_layouts.py makes from the interface constants, and every series they plot
names a published topic and a field its layout has (tests/test_campaign.py evaluates the
Foxglove paths on a recorded bag)."""
import importlib.util
import json
import re
from xml.etree import ElementTree as ET

from paths import ROOT

from hgb_core import interfaces as itf

spec = importlib.util.spec_from_file_location('gen_plot_layouts', ROOT / 'docs' / 'gen_plot_layouts.py')
gen = importlib.util.module_from_spec(spec)
spec.loader.exec_module(gen)


def test_the_shipped_layouts_are_the_generated_ones():
    assert json.loads((ROOT / 'docs' / 'foxglove' / 'hgb.json').read_text()) == gen.foxglove(), \
        'run python docs/gen_plot_layouts.py'
    assert (ROOT / 'docs' / 'plotjuggler' / 'hgb.xml').read_text() == gen.plotjuggler(), \
        'run python docs/gen_plot_layouts.py'


def _check(topic: str, fields: str):
    stream = next(s for s in itf.STREAMS if s.name == topic)
    m = re.fullmatch(r'data\[(\d+)\]', fields)
    if m:
        assert stream.msg_type == 'std_msgs/msg/Float64MultiArray'
        assert int(m.group(1)) < itf.PLOT_SLOTS * len(itf.PLOT_COLUMNS[topic])
    else:
        assert stream.msg_type == 'geometry_msgs/msg/PointStamped' and fields in ('point/x', 'point/y', 'point.x',
                                                                                 'point.y')


def test_every_series_is_a_field_of_a_published_topic():
    layout = json.loads((ROOT / 'docs' / 'foxglove' / 'hgb.json').read_text())
    paths = [p['value'] for panel in layout['configById'].values() for p in panel['paths']]
    assert len(paths) == 3 * 2 * gen.SLOTS - gen.SLOTS + 2
    for p in paths:
        topic, _, fields = p.partition('.')
        _check(topic, fields)
    curves = [c.get('name') for c in ET.parse(ROOT / 'docs' / 'plotjuggler' / 'hgb.xml').iter('curve')]
    assert len(curves) == len(paths)
    for c in curves:
        topic = next(s.name for s in sorted(itf.STREAMS, key=lambda s: -len(s.name)) if c.startswith(s.name + '/'))
        _check(topic, c[len(topic) + 1:])
    # the frequency plot's first series: identified mode 1's frequency, column 0 of slot 0
    assert paths[0] == f'{itf.IDENTIFIED_MODES_PLOT.name}.data[0]'
    assert itf.IDENTIFIED_PLOT_COLUMNS[0] == 'frequency_hz'
