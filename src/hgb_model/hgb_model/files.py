"""Reading the model's input files: a path, or a file shipped in hgb_model/data."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml


def read_text(path, default_name: str, error=ValueError) -> tuple[str, str]:
    """(text, source name) of ``path``, or of data/``default_name`` when path is None;
    an unreadable file raises ``error`` naming it."""
    if path is None:
        return resources.files('hgb_model').joinpath('data/' + default_name).read_text(), default_name
    try:
        return Path(path).read_text(), str(path)
    except OSError as exc:
        raise error(f'cannot read {path}: {exc.strerror}') from None


def read_yaml(path, default_name: str, error=ValueError):
    """(parsed YAML, source name); invalid YAML raises ``error``."""
    text, source = read_text(path, default_name, error)
    try:
        return yaml.safe_load(text), source
    except yaml.YAMLError as exc:
        raise error(f'{source}: not valid YAML ({exc})') from None
