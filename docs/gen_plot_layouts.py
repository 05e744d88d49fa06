"""Write the shipped plotting layouts from the interface constants (hgb_core.interfaces):
docs/foxglove/hgb.json (Foxglove's layout: import it under Layouts) and
docs/plotjuggler/hgb.xml (PlotJuggler: File > Load layout).  Both show the same four
plots, over time: the identified and predicted natural frequencies, their damping
factors, the model-vs-identified frequency error, and the decimated probes' x and y.
docs/plotting.md says what each shows; tests/test_plot_layouts.py checks that the shipped
files are these and that every series they plot is a number in a recorded bag.
Run: python docs/gen_plot_layouts.py
"""
import json
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

from hgb_core import interfaces as itf

DOCS = Path(__file__).parent
FOXGLOVE, PLOTJUGGLER = DOCS / 'foxglove' / 'hgb.json', DOCS / 'plotjuggler' / 'hgb.xml'
#: mode slots drawn (the first two pairs: the rig's band holds about four modes)
SLOTS = 4
COLOURS = ('#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f')


def _slot(topic: str, column: str, slot: int) -> tuple[str, int]:
    cols = itf.PLOT_COLUMNS[topic]
    return topic, slot * len(cols) + cols.index(column)


def plots() -> list[tuple[str, str, list[tuple[str, str]]]]:
    """(key, title, [(label, field path)]) of each plot; a path is TOPIC + ('.data[k]' or
    '.point.x'), Foxglove's message path syntax."""
    ident, pred, cmp_ = itf.IDENTIFIED_MODES_PLOT.name, itf.MODEL_PREDICTION_PLOT.name, itf.COMPARISON_PLOT.name

    def series(topic, column, label):
        return [(f'{label} {k + 1}', '{}.data[{}]'.format(*_slot(topic, column, k))) for k in range(SLOTS)]
    return [
        ('frequency', 'natural frequency (Hz)', series(ident, 'frequency_hz', 'identified') +
         series(pred, 'frequency_hz', 'model')),
        ('damping', 'damping factor (-)', series(ident, 'damping_factor', 'identified') +
         series(pred, 'damping_factor', 'model')),
        ('error', 'model - identified frequency, relative (-)', series(cmp_, 'frequency_error', 'mode')),
        ('probe', 'probes x, y (m), decimated', [('x', f'{itf.PROBE_DECIMATED.name}.point.x'),
                                                  ('y', f'{itf.PROBE_DECIMATED.name}.point.y')]),
    ]


def foxglove() -> dict:
    config = {}
    for key, title, paths in plots():
        config[f'Plot!{key}'] = {
            'title': title, 'paths': [{'value': p, 'enabled': True, 'timestampMethod': 'receiveTime', 'label': label,
                                       'color': COLOURS[i % len(COLOURS)]} for i, (label, p) in enumerate(paths)],
            'showXAxisLabels': True, 'showYAxisLabels': True, 'showLegend': True, 'legendDisplay': 'floating',
            'showPlotValuesInLegend': True, 'isSynced': True, 'xAxisVal': 'timestamp', 'followingViewWidth': 60}
    layout = {'direction': 'column', 'splitPercentage': 50,
              'first': {'direction': 'row', 'first': 'Plot!frequency', 'second': 'Plot!damping'},
              'second': {'direction': 'row', 'first': 'Plot!error', 'second': 'Plot!probe'}}
    return {'configById': config, 'globalVariables': {}, 'userNodes': {}, 'playbackConfig': {'speed': 1},
            'layout': layout}


def plotjuggler_name(path: str) -> str:
    """A Foxglove path as PlotJuggler names the series: '/t.data[3]' -> '/t/data[3]',
    '/t.point.x' -> '/t/point/x'."""
    topic, _, fields = path.partition('.')
    return topic + '/' + fields.replace('.', '/')


def plotjuggler() -> str:
    root = ET.Element('root')
    tabs = ET.SubElement(root, 'tabbed_widget', name='Main Window', parent='main_window')
    tab = ET.SubElement(tabs, 'Tab', tab_name='hgb', containers='1')
    outer = ET.SubElement(ET.SubElement(tab, 'Container'), 'DockSplitter', orientation='-', count='2', sizes='0.5;0.5')
    by_key = {key: (title, paths) for key, title, paths in plots()}
    for row in (('frequency', 'damping'), ('error', 'probe')):
        split = ET.SubElement(outer, 'DockSplitter', orientation='|', count='2', sizes='0.5;0.5')
        for key in row:
            title, paths = by_key[key]
            area = ET.SubElement(split, 'DockArea', name=title)
            plot = ET.SubElement(area, 'plot', style='Lines', mode='TimeSeries', flip_x='false', flip_y='false')
            ET.SubElement(plot, 'range', left='0', right='60', bottom='0', top='1')
            ET.SubElement(plot, 'limitY')
            for i, (_, p) in enumerate(paths):
                ET.SubElement(plot, 'curve', name=plotjuggler_name(p), color=COLOURS[i % len(COLOURS)])
    ET.SubElement(tabs, 'currentTabIndex', index='0')
    ET.SubElement(root, 'use_relative_time_offset', enabled='1')
    return minidom.parseString(ET.tostring(root)).toprettyxml(indent=' ')


def main():
    FOXGLOVE.parent.mkdir(exist_ok=True)
    PLOTJUGGLER.parent.mkdir(exist_ok=True)
    FOXGLOVE.write_text(json.dumps(foxglove(), indent=1) + '\n')
    PLOTJUGGLER.write_text(plotjuggler())
    print(f'wrote {FOXGLOVE} and {PLOTJUGGLER}')


if __name__ == '__main__':
    main()
