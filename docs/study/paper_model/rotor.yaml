# Calibrated by hgb-model calibrate: clearance = 3.49723e-05 +- 1.9e-06 m, feed_length = 448.781 +- 35 m, ball_stiffness = 2.73335e+06 +- 6.8e+05 N/m, ball_damping = 1771.5 +- 1.1e+03 N s/m
# rms residual 0.0736 -> 0.0134; from rig_rotor.yaml (see its comments for where the other numbers come from)
# fitted to hgb_model/data/paper_tables34.csv (sha256 9378c586420a285fec131274b5d84f274d97e2560b678f92c74827007522fe80), 9 points, mre_frequency_hz
# hgb-fit: 3b38acf656b8c91f
material: {E: 193000000000.0, G: 74000000000.0, rho: 7900.0}
shaft:
- {length: 0.02, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.02, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.03, inner_diameter: 0.0}
- {length: 0.02, outer_diameter: 0.04, inner_diameter: 0.0}
- {length: 0.02, outer_diameter: 0.04, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.03, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.03, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.02, outer_diameter: 0.03, inner_diameter: 0.0}
- {length: 0.02, outer_diameter: 0.03, inner_diameter: 0.0}
- {length: 0.055, outer_diameter: 0.022, inner_diameter: 0.0}
- {length: 0.055, outer_diameter: 0.022, inner_diameter: 0.0}
discs:
- {node: 2, mass: 1.5, Ip: 0.00376575, Id: 0.001902867}
bearings:
- {node: 7, type: gas}
- {node: 15, kxx: 2733346.7961144187, kxy: 0.0, kyx: 0.0, kyy: 2733346.7961144187,
  cxx: 1771.5027812838655, cxy: 0.0, cyx: 0.0, cyy: 1771.5027812838655}
