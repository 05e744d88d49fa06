"""OpenFOAM dictionary text from Python values (the ASCII format of v1912)."""
from __future__ import annotations

import numbers

HEADER = """/*--------------------------------*- C++ -*----------------------------------*\\
  Written by hgb-cfd (hgb_model.cfd) for OpenFOAM v1912
\\*---------------------------------------------------------------------------*/
FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    location    "{location}";
    object      {name};
}}
"""


class Raw(str):
    """Text written as it is (a keyword value such as ``uniform (0 0 0)``)."""


def value(v) -> str:
    """One value: numbers with full precision, tuples/lists in parentheses."""
    if isinstance(v, Raw):
        return str(v)
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        return repr(float(v)) if v != int(v) or abs(v) >= 1e15 else str(int(v))
    if isinstance(v, (list, tuple)):
        return '(' + ' '.join(value(x) for x in v) + ')'
    return str(v)


def entries(d: dict, indent: int = 0) -> str:
    """Dictionary entries: nested dicts become sub-dictionaries."""
    pad = ' ' * indent
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(f'{pad}{k}\n{pad}{{\n{entries(v, indent + 4)}{pad}}}\n')
        else:
            out.append(f'{pad}{k:<15} {value(v)};\n')
    return ''.join(out)


def dictionary(name: str, location: str, body: dict | str, cls: str = 'dictionary') -> str:
    """A whole file: the FoamFile header and the body (a dict, or text as it is)."""
    text = body if isinstance(body, str) else entries(body)
    return HEADER.format(cls=cls, location=location, name=name) + '\n' + text + '\n// end\n'
