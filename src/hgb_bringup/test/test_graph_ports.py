"""hgb-graph's ports: the live view on a free one unless told."""


def test_dashboard_without_a_port_takes_a_free_one():
    """hgb-graph --dashboard with no PORT (make demo) asks the kernel for a free port, one
    that can be bound at once, instead of a fixed 5006 another run may hold."""
    import socket

    from hgb_bringup.launching import free_port
    taken = socket.socket()
    taken.bind(('127.0.0.1', 0))
    try:
        p = free_port()
        assert p != taken.getsockname()[1] and 1024 <= p <= 65535
        with socket.socket() as s:
            s.bind(('127.0.0.1', p))
    finally:
        taken.close()
