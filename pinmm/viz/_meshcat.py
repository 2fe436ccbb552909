"""meshcat, imported on first use (it pulls in zmq, tornado and umsgpack: ~0.3 s), without
its pyzmq DeprecationWarning; and the colour conversion meshcat materials need."""

from __future__ import annotations

__all__ = ["import_meshcat", "hex_color"]


def import_meshcat():
    """Import meshcat (and its ``animation`` and ``geometry`` modules) without the pyzmq
    DeprecationWarning about zmq.eventloop.ioloop; return the meshcat module."""
    import warnings
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="meshcat")
        warnings.filterwarnings("ignore", message=".*zmq.eventloop.ioloop.*")
        import meshcat
        import meshcat.animation  # noqa: F401
        import meshcat.geometry  # noqa: F401
    return meshcat


def hex_color(rgb) -> int:
    """0xRRGGBB of a colour (r, g, b) with components in [0, 1]."""
    r, g, b = (int(round(255 * c)) for c in rgb[:3])
    return (r << 16) + (g << 8) + b
