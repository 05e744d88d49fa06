"""Rewrite the generated tables of docs/interfaces.md from the code.

The topic table comes from hgb_core.interfaces.STREAMS, the parameter tables
from each node module's PARAMS; the prose around them is hand-written.
tests/test_interfaces_doc.py fails when the page and the code disagree:
run ``python docs/gen_interfaces_tables.py`` after changing either.
"""
import importlib
import re
from pathlib import Path

from hgb_core import interfaces as itf

DOC = Path(__file__).with_name('interfaces.md')
NODE_MODULES = ('hgb_sensors.sensor_node', 'hgb_injection.injection_node', 'hgb_model.model_node',
                'hgb_identification.identification_node', 'hgb_sensors.recorder_node', 'hgb_injection.supervisor_node',
                'hgb_dashboard.dashboard_node')
QOS = {'reliable': 'reliable, volatile', 'best_effort': 'best effort, volatile',
       'latched': 'reliable, transient local', 'diagnostics': 'reliable, volatile'}


def topics() -> str:
    rows = ['| topic | type | units | frame | QoS | rate | publishers | subscribers |',
            '|---|---|---|---|---|---|---|---|']
    for s in itf.STREAMS:
        rows.append(f'| `{s.name}` | `{s.msg_type}` | {s.units} | {s.frame or "-"} | {QOS[s.qos]}, depth {s.depth} '
                    f'| {s.rate} | {", ".join(s.publishers)} | {", ".join(s.subscribers)} |')
    return '\n'.join(rows)


def parameters() -> str:
    out = []
    for mod in NODE_MODULES:
        pkg, node = mod.split('.')
        out += [f'### `{node}` ({pkg})', '', '| parameter | default | range | description |', '|---|---|---|---|']
        for p in importlib.import_module(mod).PARAMS:
            rng = '-' if p.lo is None else f'[{p.lo:g}, {p.hi:g}]'
            d = p.default
            if isinstance(d, list):
                dv = '`[' + ', '.join(str(v) for v in d) + ']`'
            else:
                dv = f'`{d!r}`'
            out.append(f'| `{p.name}` | {dv} | {rng} | {p.description} |')
        out.append('')
    return '\n'.join(out).rstrip()


def replace(text: str, name: str, body: str) -> str:
    pat = re.compile(rf'(<!-- BEGIN {name} -->\n).*?(\n<!-- END {name} -->)', re.S)
    if not pat.search(text):
        raise SystemExit(f'{DOC}: no <!-- BEGIN {name} --> ... <!-- END {name} --> markers')
    return pat.sub(lambda m: m.group(1) + body + m.group(2), text)


def main():
    text = DOC.read_text()
    text = replace(text, 'topics', topics())
    text = replace(text, 'parameters', parameters())
    DOC.write_text(text)
    print(f'rewrote the generated tables of {DOC}')


if __name__ == '__main__':
    main()
