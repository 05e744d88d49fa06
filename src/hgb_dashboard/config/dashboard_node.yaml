# dashboard_node defaults (hgb_dashboard/ros.py declares them with ranges). SI units.
dashboard_node:
  ros__parameters:
    port: 5006                # --port wins
    host: 127.0.0.1           # loopback only; another address opens the read-only page to that network
    update_rate: 10.0         # page updates per second (Hz)
    trace_s: 2.0              # probe samples kept (s)
    spectrogram_s: 300.0      # waterfall history (s)
    probe_stale_s: 1.0        # probe silence before the page says STALE (s)
    guard_damping: 0.02       # the supervisor's guard level until its /diagnostics give it (-)
    clearance: 0.0            # the orbit's clearance circle (m); 0: none (hgb-graph passes the rig bearing's)
