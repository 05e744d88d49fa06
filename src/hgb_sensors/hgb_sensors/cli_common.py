"""The command-line contract every hgb tool shares: bad input is one line on
stderr and exit code 2, never argparse's usage dump or a traceback."""
from __future__ import annotations

import argparse


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


class Parser(argparse.ArgumentParser):
    """argparse, with its errors raised as UsageError for the tool's one-line message."""

    def error(self, message):
        raise UsageError(message)
