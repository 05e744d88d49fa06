"""The rclpy side of hgb_core that every node shares (:mod:`.common`): QoS profiles
of the interface table, parameters declared with descriptors and ranges, the
/diagnostics status, the message classes of the probe codec, the spin-and-shutdown
loop.  The one package of the toolkit's base that imports rclpy.

May import: hgb_core, rclpy and the common_interfaces messages.
"""
