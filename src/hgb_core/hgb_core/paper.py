"""The paper's constants, each defined once (ROS-free).

"The paper" is the seed of this project (``shared/seed/hybrid-gas-bearing-paper.txt``):
the article whose rig, model and results the toolkit reproduces.  Tables 3-4 (the
measured and the MRE's natural frequencies and damping factors) are data, in
``hgb_model/data/paper_tables34.csv``; the rest of what the code compares with is here.
"""
from __future__ import annotations

#: The paper, as reports cite it: its title (the copy the project has names no authors).
CITATION = 'Improvement of Dynamic Performance of Hybrid Gas Bearings via Adjustable Lubrication'

#: Its injection levels, "4, 6, 8 bar", read as absolute pressures (Pa): its CFD
#: inlets are 400, 600 and 800.5 kPa against a 100 kPa outlet (Table 1).
PAPER_LEVELS = {4: 400e3, 6: 600e3, 8: 800.5e3}

#: Table 2: the film force on one orifice's quarter bearing (N), speed (rpm) ->
#: level (bar) -> (CFD, MRE).
TABLE2 = {5000: {4: (39.8, 55.22), 6: (46.2, 79.40), 8: (53.7, 104.04)},
          10000: {4: (39.4, 55.24), 6: (46.0, 79.42), 8: (53.5, 104.06)}}

#: Table 5: the threshold speed (rpm) of each strategy, by the paper's MRE model.
#: It is theory: nothing in Table 5 is measured.
TABLE5 = {'a': 8400, 'b': 20000, 'c': 28000, 'd': 13000, 'e': 22000}
