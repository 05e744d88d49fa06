"""The rig's live view in the browser: orbit, traces, spectrum and waterfall, the
Campbell diagram and damping factors (identified against predicted), the
injection and every node's health (Bokeh server; ``hgb-dashboard``)."""
