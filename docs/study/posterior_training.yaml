# The full-model evaluations the posterior's surrogate is trained on (hgb-model
# posterior, docs/fidelity.md): every uncertain input of the calibration sampled over
# its prior's support by a scrambled Sobol sequence, no refit; at each point the
# model's 18 numbers of Tables 3-4 (the vertical rule's mode: the one the vertical
# probes and the vertical feed pair see) and thresholds a-e.
#   hgb-model study docs/study/posterior_training.yaml --out DIR --workers 2
grid: 48x16
design: {sobol: 256, seed: 37}
parameters:
  clearance: {range: [18.0e-6, 32.0e-6]}                          # m, radial
  orifices.throttle_area: {range: [2.5e-8, 1.5e-7], log: true}    # m^2
  rotor.ball_stiffness: {range: [1.0e6, 1.0e7], log: true}        # N/m
  rotor.ball_damping: {range: [100.0, 5000.0], log: true}         # N s/m
  orifices.pocket_volume: {range: [1.0e-9, 5.0e-8], log: true}    # m^3, the fed pocket: 1-50 mm^3
  length_to_diameter: {range: [0.75, 1.25]}                       # L / D
  orifices.axial_fraction: {range: [0.3, 0.5]}                    # axial position / L (0.5 centred)
  orifices.dead_volume: {range: [0.0, 1.0e-6]}                    # m^3 at the unfed orifices
  discharge_coefficient: {range: [0.6, 1.2]}                      # the curtain's C_d: the CFD's turbulence models
observables: vertical
strategies: [a, b, c, d, e]
speeds: 2000:40000:250
