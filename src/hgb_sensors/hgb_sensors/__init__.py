"""Probe, encoder and pressure acquisition for the hybrid gas bearing rig, with a simulated backend; home of the graph's interface constants and the probe-block codec."""
