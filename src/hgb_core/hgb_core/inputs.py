"""Bounded input files (ROS-free): every YAML or CSV file a tool reads goes through
here, so that a hostile or mistaken file gets one clear message instead of a hang.

* a file is at most :data:`MAX_FILE_BYTES`;
* YAML aliases (``*name``, the "billion laughs" bomb) are refused, the rig's files
  have none;
* error messages quote at most :data:`QUOTE_CHARS` characters of a value.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

#: The largest input file read (bytes): the rig's files are a few kB.
MAX_FILE_BYTES = 1_000_000
#: The longest quote of a value in an error message (characters).
QUOTE_CHARS = 60


def quote(value: Any, n: int = QUOTE_CHARS) -> str:
    """``repr(value)``, cut to ``n`` characters (a nested value is never printed whole)."""
    text = repr(value)
    return text if len(text) <= n else text[:n - 3] + '...'


class _NoAliases(yaml.SafeLoader):
    """PyYAML's safe loader with aliases refused (their expansion is what a YAML bomb
    exploits; an anchor alone is harmless)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, f'YAML alias *{event.anchor} is not accepted '
                                              '(write the value out)', event.start_mark)
        return super().compose_node(parent, index)


def read_bounded(path: str | Path, error: type[Exception] = ValueError, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of a file of at most ``max_bytes``; ``error`` names the problem."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise error(f'{path}: {size} bytes, more than the limit of {max_bytes} for an input file')
        return p.read_text()
    except OSError as exc:
        raise error(f'cannot read {path}: {exc.strerror or exc}') from None
    except UnicodeDecodeError:
        raise error(f'{path}: not a text file (UTF-8)') from None


def parse_yaml(text: str, source: str, error: type[Exception] = ValueError) -> Any:
    """Parsed YAML without aliases; ``error`` with a one-line reason otherwise."""
    if len(text) > MAX_FILE_BYTES:
        raise error(f'{source}: {len(text)} characters, more than the limit of {MAX_FILE_BYTES}')
    try:
        return yaml.load(text, Loader=_NoAliases)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise error(yaml_message(exc, source)) from None


def yaml_message(exc: yaml.YAMLError, source: str) -> str:
    """One line for a YAML error: the file, line and column of the problem itself (not
    of the block it is in), what is wrong, the line's text, and where the block began."""
    mark = getattr(exc, 'problem_mark', None)
    problem = getattr(exc, 'problem', None)
    if mark is None or problem is None:
        return f'{source}: not valid YAML ({" ".join(str(exc).split())[:QUOTE_CHARS * 3]})'
    line = (mark.buffer or '').split('\n')[mark.line] if mark.buffer else ''
    text = f'{source}:{mark.line + 1}:{mark.column + 1}: not valid YAML: {problem}'
    if line.strip():
        text += f' in {quote(line.strip())}'
    context, cmark = getattr(exc, 'context', None), getattr(exc, 'context_mark', None)
    if context and cmark is not None and cmark.line != mark.line:
        text += f' ({context} from line {cmark.line + 1})'
    return text


def load_yaml(path: str | Path, error: type[Exception] = ValueError) -> Any:
    """A YAML file, bounded in size and without aliases."""
    return parse_yaml(read_bounded(path, error), str(path), error)
