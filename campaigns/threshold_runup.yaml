# Run-ups through the stability threshold: no injection (strategy a, the model's threshold
# near 10900 rpm, the paper's model's 8400 rpm) and strategy b (the model's 18653 rpm), each
# from well below it at 100 rpm/s.  On the twin the journal touches down past the threshold
# (sensor_node: ERROR); on the rig, stop the run-up by hand at the first sign of growth.
# hgb-campaign run campaigns/threshold_runup.yaml --out OUT
steps:
  - {label: a run-up, ramp: {from: 7000, to: 12500, rpm_per_s: 100}, strategy: a, settle_s: 3}
  - {label: b run-up, ramp: {from: 16000, to: 20500, rpm_per_s: 100}, strategy: b, settle_s: 3}
