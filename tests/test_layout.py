"""The layout's rules, held by parsing every import with ``ast`` (README, "Layout").

* Packages import one way: hgb_core <- hgb_ros <- {hgb_sensors, hgb_injection,
  hgb_model} <- {hgb_identification, hgb_dashboard} <- hgb_bringup (the application:
  graph runner, campaigns, launch file, graph parameter files).  Packages of one layer
  never import each other.
* Inside hgb_model: the helpers (files, plots) <- film <- {rotor, cfd} <- {twin,
  studies} <- {cli, model_node}; twin and studies never import each other.
* No circle in the import graph, lazy (function-level) imports included.
* Code outside an hgb_model subpackage imports the names its ``__init__`` lists (or
  its ``cli`` module), never one of its modules.
* hgb_core imports nothing of ROS, and the libraries import without rclpy.
* Each package.xml declares exactly the packages its code imports.
* No module of src/ is over 400 lines.
"""
from __future__ import annotations

import ast
import subprocess
import sys
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'src'
RANKS = {'hgb_core': 0, 'hgb_ros': 1, 'hgb_sensors': 2, 'hgb_injection': 2, 'hgb_model': 2,
         'hgb_identification': 3, 'hgb_dashboard': 3, 'hgb_bringup': 4}
#: hgb_model's units (a subpackage, or a top-level module) and their layer
MODEL_RANKS = {'hgb_model.files': 0, 'hgb_model.plots': 0, 'hgb_model.divergence': 0, 'hgb_model.film': 1, 'hgb_model.film_work': 2, 'hgb_model.rotor': 2,
               'hgb_model.cfd': 2, 'hgb_model.twin': 3, 'hgb_model.studies': 3, 'hgb_model.derived': 4,
               'hgb_model.cli': 5, 'hgb_model.model_node': 4, 'hgb_model': 4}
SUBPACKAGES = ('hgb_model.film', 'hgb_model.rotor', 'hgb_model.cfd', 'hgb_model.twin', 'hgb_model.studies')
#: what a package.xml calls each third-party import (rosdep keys; the -pip keys
#: rosdistro lacks are defined in ros2_ws/rosdep.yaml)
ROSDEP = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
          'matplotlib': 'python3-matplotlib', 'rosbags': 'python3-rosbags-pip', 'mcap': 'python3-mcap-pip',
          'nidaqmx': 'python3-nidaqmx-pip', 'distributed': 'python3-distributed-pip', 'pyarrow': 'python3-pyarrow-pip',
          'bokeh': 'python3-bokeh-pip', 'tornado': 'python3-tornado', 'numba': 'python3-numba',
          'sklearn': 'python3-sklearn', 'emcee': 'python3-emcee-pip', 'arviz': 'python3-arviz-pip',
          'threadpoolctl': 'python3-threadpoolctl-pip'}
ROS_PREFIXES = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'launch', 'ament_index')
#: files outside a package's Python package whose imports its package.xml declares too
EXTRA_FILES = {'hgb_bringup': ('launch/rig.launch.py',)}


def launched() -> set[str]:
    """The packages hgb_bringup starts as executables (its launch file's nodes; hgb-graph's
    dashboard; the campaign's recorder): run-time dependencies its package.xml declares."""
    from hgb_bringup.graph import read_nodes
    return {pkg for pkg, _, _ in read_nodes(SRC / 'hgb_bringup' / 'launch' / 'rig.launch.py')} | \
        {'hgb_dashboard', 'hgb_sensors'}
ROS_SUFFIXES = ('_msgs', '_srvs', '_interfaces')


def rel(path: Path) -> Path:
    return path.relative_to(ROOT) if path.is_relative_to(ROOT) else path


def is_ros(top: str) -> bool:
    return top.startswith(ROS_PREFIXES) or top.endswith(ROS_SUFFIXES)


@lru_cache(maxsize=None)
def modules() -> dict[str, Path]:
    """Every module of the packages' code (not their tests, not setup.py): name -> path."""
    out = {}
    for pkg in RANKS:
        for p in (SRC / pkg / pkg).rglob('*.py'):
            parts = p.relative_to(SRC / pkg).with_suffix('').parts
            name = '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)
            out[name] = p
    return out


def imports_of(path: Path, name: str) -> list[tuple[str, list[str], int]]:
    """(absolute module, imported names, line) of every import in a file, lazy ones too."""
    is_pkg = path.name == '__init__.py'
    out = []
    for n in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(n, ast.Import):
            out += [(a.name, [], n.lineno) for a in n.names]
        elif isinstance(n, ast.ImportFrom):
            if n.level:
                base = name.split('.') if is_pkg else name.split('.')[:-1]
                base = base[:len(base) - (n.level - 1)]
                mod = '.'.join(base + ([n.module] if n.module else []))
            else:
                mod = n.module
            out.append((mod, [a.name for a in n.names], n.lineno))
    return out


@lru_cache(maxsize=None)
def edges() -> dict[str, set[tuple[str, int]]]:
    """Module -> the project modules it imports (a ``from pkg import mod`` counts as mod)."""
    mods = modules()
    out = {}
    for name, path in mods.items():
        targets = set()
        for mod, names, line in imports_of(path, name):
            hit = [f'{mod}.{n}' for n in names if f'{mod}.{n}' in mods]
            if hit:
                targets.update((h, line) for h in hit)
            if mod in mods and len(hit) < len(names) or mod in mods and not names:
                targets.add((mod, line))
        out[name] = {(t, line) for t, line in targets if t != name}
    return out


def unit(module: str) -> str:
    """The hgb_model unit a module belongs to."""
    for u in sorted(MODEL_RANKS, key=len, reverse=True):
        if module == u or module.startswith(u + '.'):
            return u
    raise KeyError(module)


def test_packages_import_downward():
    bad = []
    for name, targets in edges().items():
        me = name.split('.')[0]
        for t, line in targets:
            other = t.split('.')[0]
            if other != me and RANKS[other] >= RANKS[me]:
                bad.append(f'{rel(modules()[name])}:{line} {name} imports {t}')
    assert not bad, 'upward or sideways imports between packages:\n' + '\n'.join(bad)


def test_model_layers_import_downward():
    bad = []
    for name, targets in edges().items():
        if not name.startswith('hgb_model'):
            continue
        me = unit(name)
        for t, line in targets:
            if not t.startswith('hgb_model'):
                continue
            other = unit(t)
            if other != me and MODEL_RANKS[other] >= MODEL_RANKS[me]:
                bad.append(f'{rel(modules()[name])}:{line} {name} ({me}) imports {t} ({other})')
    assert not bad, 'upward or sideways imports inside hgb_model:\n' + '\n'.join(bad)


def test_no_import_circles():
    graph = {k: {t for t, _ in v} for k, v in edges().items()}
    index, low, stack, on, circles = {}, {}, [], set(), []

    def visit(v):                                   # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))
    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not circles, f'import circles: {circles}'


def test_the_rules_find_a_planted_circle_and_upward_import(tmp_path, monkeypatch):
    """The checks above can fail: a circle and an upward import planted in a tree."""
    core = tmp_path / 'hgb_core' / 'hgb_core'
    film = tmp_path / 'hgb_model' / 'hgb_model' / 'film'
    for d in (core, film):
        d.mkdir(parents=True)
        (d / '__init__.py').write_text('')
    (film.parent / '__init__.py').write_text('')
    (core / 'a.py').write_text('from .b import x\n')
    (core / 'b.py').write_text('def f():\n    from hgb_core.a import y\n    from hgb_model.film import Bearing\n')
    monkeypatch.setattr(sys.modules[__name__], 'SRC', tmp_path)
    monkeypatch.setattr(sys.modules[__name__], 'RANKS', {'hgb_core': 0, 'hgb_model': 2})
    modules.cache_clear()
    edges.cache_clear()
    try:
        with pytest.raises(AssertionError, match=r"import circles: \[\['hgb_core.a', 'hgb_core.b'\]\]"):
            test_no_import_circles()
        with pytest.raises(AssertionError, match='hgb_core.b imports hgb_model.film'):
            test_packages_import_downward()
    finally:
        modules.cache_clear()
        edges.cache_clear()


def public_names(sub: str) -> set[str]:
    path = SRC / 'hgb_model' / Path(*sub.split('.')) / '__init__.py'
    for n in ast.parse(path.read_text()).body:
        if isinstance(n, ast.Assign) and any(getattr(t, 'id', None) == '__all__' for t in n.targets):
            return set(ast.literal_eval(n.value))
    return set()


def outside_files():
    """Files that use hgb_model from outside a subpackage: its top-level modules, the
    other packages, the tests, benchmarks and docs scripts."""
    for p in sorted(ROOT.glob('*/**/*.py')):
        rel = p.relative_to(ROOT)
        if rel.parts[0] in ('.venv', 'ros2_ws') or 'build' in rel.parts or \
                any(part.startswith('.venv') for part in rel.parts):    # the benchmarks' peer venvs too
            continue
        yield p


def test_subpackages_are_used_through_their_public_names():
    bad = []
    for p in outside_files():
        rel = p.relative_to(ROOT)
        inside = next((s for s in SUBPACKAGES if rel.parts[:3] == ('src', 'hgb_model', 'hgb_model')
                       and rel.parts[3:4] == (s.split('.')[1],)), None)
        for mod, names, line in imports_of(p, 'x'):
            if not mod:
                continue
            sub = next((s for s in SUBPACKAGES if mod == s or mod.startswith(s + '.')), None)
            if sub is None or sub == inside:
                continue
            if mod == sub:
                missing = [n for n in names if n not in public_names(sub) and n != 'cli']
                if missing:
                    bad.append(f'{rel}:{line} {", ".join(missing)} not in {sub}.__all__')
            elif mod != sub + '.cli':
                bad.append(f'{rel}:{line} imports the module {mod} (use {sub})')
    assert not bad, '\n'.join(bad)


def test_core_is_ros_free_and_the_libraries_import_without_rclpy():
    for name, path in modules().items():
        if name.startswith('hgb_core'):
            ros = [m for m, _, _ in imports_of(path, name) if m and is_ros(m.split('.')[0])]
            assert not ros, f'{name} imports {ros}'
    libraries = [n for n in modules() if not n.endswith('_node') and not n.startswith('hgb_ros')
                 and n.split('.')[-1] not in ('graph', 'campaign')]
    code = ('import sys\nfor m in ("rclpy", "rclpy.node", "std_msgs", "sensor_msgs", "diagnostic_msgs"):\n'
            '    sys.modules[m] = None\nimport importlib\n'
            f'for m in {libraries!r}:\n    importlib.import_module(m)\nprint(len({libraries!r}))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout) == len(libraries) > 60


def declared(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / 'package.xml').getroot()
    return {e.text.strip() for tag in ('exec_depend', 'depend') for e in root.findall(tag)}


@pytest.mark.parametrize('pkg', sorted(RANKS))
def test_package_xml_declares_exactly_what_the_package_imports(pkg):
    needed, unknown = set(), []
    files = [(name, path) for name, path in modules().items() if name.split('.')[0] == pkg]
    files += [(f'{pkg}.launch', SRC / pkg / f) for f in EXTRA_FILES.get(pkg, ())]
    for name, path in files:
        for mod, _, line in imports_of(path, name):
            top = mod.split('.')[0]
            if top == pkg or top in sys.stdlib_module_names or top == '__future__':
                continue
            if top in RANKS or is_ros(top):
                needed.add(top)
            elif top in ROSDEP:
                needed.add(ROSDEP[top])
            else:
                unknown.append(f'{path.relative_to(ROOT)}:{line} {top}')
    assert not unknown, f'imports with no rosdep key in this test: {unknown}'
    if pkg == 'hgb_bringup':
        needed |= launched()
    have = declared(pkg)
    assert needed <= have, f'{pkg}/package.xml lacks {sorted(needed - have)}'
    assert have <= needed, f'{pkg}/package.xml declares {sorted(have - needed)}, which its code never imports'


def test_no_module_over_400_lines():
    long = {n: len(p.read_text().splitlines()) for n, p in modules().items()}
    assert max(long.values()) <= 400, sorted(((v, k) for k, v in long.items()), reverse=True)[:3]


def test_sensor_backends_are_registered_and_complete():
    from hgb_core.backend import GROUP, backend_names, load_backend
    assert {'table', 'twin', 'replay', 'daqmx'} <= set(backend_names()), GROUP
    common = ('create', 'problems', 'values', 'condition', 'apply', 'measured_pressures', 'supply_pressure',
              'close')
    for name in ('table', 'twin', 'replay', 'daqmx'):
        cls = load_backend(name)
        need = common + (('take',) if cls.timed else ('block', 'skip'))
        missing = [m for m in need if not callable(getattr(cls, m, None))]
        assert not missing, (name, missing)
        assert cls.timed == (name == 'daqmx')
    with pytest.raises(KeyError):
        load_backend('no-such-backend')


def test_no_test_that_cannot_fail():
    """Patterns that make an assertion vacuous: ``np.all``/``numpy.all`` of a generator
    (a generator object is truthy), an ``assert`` of a constant, a bare ``except`` (or
    one of Exception, BaseException, AssertionError) whose body is only ``pass``: it
    swallows the assertion it guards.  Catching the error a property test expects
    (``except UsageError: pass``) is fine."""
    bad = []
    for p in sorted(list(ROOT.glob('tests/*.py')) + list(SRC.glob('*/test/*.py'))):
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and n.func.attr == 'all' \
                    and getattr(n.func.value, 'id', '') in ('np', 'numpy') and n.args \
                    and isinstance(n.args[0], ast.GeneratorExp):
                bad.append(f'{rel(p)}:{n.lineno} np.all over a generator')
            elif isinstance(n, ast.Assert) and isinstance(n.test, ast.Constant):
                bad.append(f'{rel(p)}:{n.lineno} assert of a constant')
            elif isinstance(n, ast.ExceptHandler) and all(isinstance(s, ast.Pass) for s in n.body) and (
                    n.type is None or getattr(n.type, 'id', '') in ('Exception', 'BaseException', 'AssertionError')):
                bad.append(f'{rel(p)}:{n.lineno} except: pass')
    assert not bad, '\n'.join(bad)


@pytest.mark.parametrize('pkg', sorted(RANKS))
def test_the_install_tree_holds_exactly_the_executables_setup_py_declares(pkg):
    """colcon's install tree is derived from setup.py: an executable a package no longer
    declares must not outlive it there (make setup rebuilds the trees when a setup file
    changes)."""
    import re
    setup = (SRC / pkg / 'setup.py').read_text()
    scripts = setup.split("'console_scripts'", 1)[1].split(']', 1)[0] if "'console_scripts'" in setup else ''
    declared_exes = set(re.findall(r"'([\w-]+) = [\w.]+:\w+'", scripts))
    lib = ROOT / 'ros2_ws' / 'install' / pkg / 'lib' / pkg
    installed = {p.name for p in lib.iterdir()} if lib.is_dir() else set()
    assert installed == declared_exes, f'{pkg}: installed {sorted(installed)}, setup.py {sorted(declared_exes)}'


def test_micrometres_are_written_as_um_with_the_micro_sign():
    """Text a person reads says µm, not "um" (a number or a format field before it, or "(um)"):
    every string literal of the packages' code; names such as x_um are keys, not text."""
    import ast
    import re
    bad = re.compile(r'(\d|\}) um\b|\(um\)')
    found = []
    for _name, path in modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and bad.search(node.value):
                found.append(f'{path.relative_to(ROOT)}:{node.lineno}')
            elif isinstance(node, ast.JoinedStr):
                text = ''.join(v.value if isinstance(v, ast.Constant) else '}' for v in node.values)
                if bad.search(text):
                    found.append(f'{path.relative_to(ROOT)}:{node.lineno}')
    assert not found, found


def test_every_json_printed_goes_through_the_strict_encoder():
    """A tool's --json is printed with hgb_core.cli_common.json_text (no NaN, no Infinity),
    never with json.dumps directly."""
    import ast
    direct = []
    for path in modules().values():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'print' and node.args:
                arg = node.args[0]
                if isinstance(arg, ast.Call) and ast.unparse(arg.func) == 'json.dumps':
                    direct.append(f'{path.relative_to(ROOT)}:{node.lineno}')
    assert not direct, direct


def test_every_project_name_a_benchmark_or_docs_script_imports_exists():
    """The benchmarks and the docs' scripts run by hand, not in the suite: each name they
    import from the project is there (a moved function broke three benchmarks unseen)."""
    import importlib
    bad = []
    scripts = sorted((ROOT / 'benchmarks').glob('*.py')) + sorted((ROOT / 'docs').glob('**/*.py'))
    for p in scripts:
        for mod, names, line in imports_of(p, 'x'):
            if not mod or not mod.split('.')[0].startswith('hgb_'):
                continue
            try:
                m = importlib.import_module(mod)
            except ImportError as exc:
                bad.append(f'{p.relative_to(ROOT)}:{line} {mod}: {exc}')
                continue
            bad += [f'{p.relative_to(ROOT)}:{line} {mod}.{n} does not exist' for n in names
                    if not hasattr(m, n) and not (hasattr(m, '__path__') and importlib.util.find_spec(f'{mod}.{n}'))]
    assert len(scripts) > 20 and not bad, '\n'.join(bad)


def test_import_order_waits_exactly_in_the_fingerprinted_modules():
    """ruff.toml exempts from import sorting (I) exactly the modules whose syntax trees
    fingerprint the shipped derived files: no more (the rule holds elsewhere), no fewer."""
    import tomllib

    from hgb_model.derived import POSTERIOR_CODE, STUDY_CODE, module_files
    conf = tomllib.loads((ROOT / 'ruff.toml').read_text())
    exempt = {p.resolve() for pattern, rules in conf['lint']['per-file-ignores'].items() if 'I' in rules
              for p in ROOT.glob(pattern)}
    assert 'I' in conf['lint']['select']
    assert exempt == {p.resolve() for p in module_files(STUDY_CODE + POSTERIOR_CODE).values()}
