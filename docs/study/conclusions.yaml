# The dense study of the paper's three conclusions (docs/fidelity.md): the feed and
# bearing assumptions Tables 3-4 cannot pin down, sampled by a scrambled Sobol
# sequence; at each point the clearance and the ball bearing are refitted to
# Tables 3-4 (chi-square, hgb_model.studies.consistency) and thresholds a-e found.
#   hgb-model study docs/study/conclusions.yaml --out DIR
grid: 36x12
design: {sobol: 512, seed: 25}
parameters:
  orifices.pocket_volume: {range: [1.0e-9, 5.0e-8], log: true}    # m^3, the fed pocket: 1-50 mm^3
  orifices.throttle_area: {range: [2.5e-8, 1.0e-7], log: true}    # m^2; wider cannot carry the rotor at 400 kPa
  length_to_diameter: {range: [0.75, 1.25]}                       # L / D
  orifices.axial_fraction: {values: [0.5, 0.3]}                   # centred, or 0.2 L off-centre
  orifices.dead_volume: {range: [0.0, 1.0e-6]}                    # m^3 at the unfed orifices: 0 to 1 cm^3
  measured_mode: {values: [nearest, forward, backward]}           # which member of the split pair was measured
refit: [clearance, ball_stiffness, ball_damping]
strategies: [a, b, c, d, e]
speeds: 2000:40000:250
