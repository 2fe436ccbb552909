"""The rigid-body system: the URDF, the Pinocchio model, and the force elements.

Its public name (``__all__``) is :class:`LRU` (:mod:`pinmm.system.cache`), the thread-safe
least-recently-used map of the model cache, which the applications use to keep what they
computed (a lookup never stores or drops an entry); the system's classes are reached from the
top level (:class:`pinmm.MobileManipulator`, :class:`pinmm.Arm`, :func:`pinmm.generate_urdf`).
The name is imported on first use (:mod:`pinmm._lazy`).
"""

from .._lazy import lazy_package

lazy_package(__name__, {"LRU": ".cache"})

__all__ = ["LRU"]
