"""Reading the model's input files: a path, or a file shipped in hgb_model/data."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from hgb_core.inputs import parse_yaml, read_bounded
from hgb_core.provenance import sha256_text

#: The comment line a calibrated file carries: the fit it comes from (same id in its pair).
FIT_TAG = '# hgb-fit: '


def read_text(path, default_name: str, error=ValueError) -> tuple[str, str]:
    """(text, source name) of ``path``, or of data/``default_name`` when path is None;
    an unreadable file raises ``error`` naming it."""
    if path is None:
        return resources.files('hgb_model').joinpath('data/' + default_name).read_text(), default_name
    if not Path(path).exists() and Path(path).name == default_name:
        shipped = resources.files('hgb_model').joinpath('data/' + default_name)
        raise error(f'cannot read {path}: no such file in {Path.cwd()} (the shipped {default_name}, used when the '
                    f'option is not given, is {shipped})')
    return read_bounded(path, error), str(path)


def read_yaml(path, default_name: str, error=ValueError):
    """(parsed YAML, source name); invalid YAML, an alias, a file over the size limit
    (hgb_core.inputs) raise ``error``."""
    text, source = read_text(path, default_name, error)
    return parse_yaml(text, source, error), source


def file_record(path, default_name: str, error=ValueError) -> dict:
    """``{path, sha256}`` of an input file (the shipped one when path is None)."""
    text, source = read_text(path, default_name, error)
    return {'path': source if path is not None else 'hgb_model/data/' + default_name, 'sha256': sha256_text(text)}


def fit_of(path, default_name: str) -> str | None:
    """The fit id a calibrated file carries (``# hgb-fit: ID``), or None."""
    try:
        text, _ = read_text(path, default_name)
    except ValueError:
        return None
    for line in text.splitlines():
        if line.startswith(FIT_TAG):
            return line[len(FIT_TAG):].strip()
    return None


def mixed_fits(rotor_file, bearing_file) -> str | None:
    """A warning when the rotor and bearing files come from different fits (a calibrated
    rotor with the shipped bearing, say), else None."""
    r, b = fit_of(rotor_file, 'rig_rotor.yaml'), fit_of(bearing_file, 'rig_bearing.yaml')
    if r == b:
        return None
    return (f'the rotor file ({rotor_file or "shipped"}, fit {r or "none"}) and the bearing file '
            f'({bearing_file or "shipped"}, fit {b or "none"}) come from different fits; give both files of one fit')
