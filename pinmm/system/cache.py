"""A cache of built Pinocchio models: :func:`cached_model`.

A Pinocchio model (:class:`pinmm.system.build.BuiltModel`) depends only on the rigid-body
fields of :class:`pinmm.Params` (:data:`RIGID_FIELDS`: m_B [kg], I_G [kg m^2], a, b, c, e,
l1, l2 [m], m1, m2 [kg]), the gravity g [m/s^2] (set on the model, -g along Y of {S}), the URDF
(pinmm's generated one, or a file's text) and the URDF's names of the parts pinmm needs. The
design page rebuilds its linear model on every change of a control, twice (with and without
interaction), and most changes touch no rigid-body field; :func:`pinmm.simulate` and
:func:`pinmm.linear.linearize` build a :class:`pinmm.MobileManipulator` each call. The cache
keeps the last :data:`MAX_MODELS` models, least recently used first out.

What a caller gets is its own: a copy of the cached ``pin.Model`` (about 30 us) and its own
dicts of names and ids, so that no caller can change the cached model or another caller's (a
MobileManipulator copies its model for its zero-gravity twin and makes its own ``pin.Data``).
A generated URDF is not validated again (:func:`pinmm.system.urdf.validate_urdf` is for a
user's file; the Pinocchio model is still checked against ``params`` on every miss); a file is
read on every call, so that a file changed on disk is built anew. Keys compare the floats
exactly (``float.hex``: -0.0 and 0.0 write different URDF text). Thread-safe (the design
page's threads share it).
"""

from __future__ import annotations

import threading
from collections import OrderedDict

from ..errors import InputError
from ..params import Params
from .build import GENERATED, BuiltModel, build_from_text, build_model
from .urdf import (DEFAULT_AXLES, DEFAULT_END_EFFECTOR, DEFAULT_JOINTS, check_names,
                   generate_urdf, read_urdf)

__all__ = ["RIGID_FIELDS", "MAX_MODELS", "LRU", "ModelCache", "MODEL_CACHE", "cached_model",
           "rigid_key"]

#: The fields of Params that enter the URDF (the rigid bodies); of the others (springs, dampers,
#: road, speeds) only the gravity g is part of the built model (a key of its own).
RIGID_FIELDS = ("m_B", "I_G", "a", "b", "c", "e", "l1", "l2", "m1", "m2")
#: Models kept by :data:`MODEL_CACHE` (a few kB each).
MAX_MODELS = 64


def rigid_key(params: Params) -> tuple[str, ...]:
    """The exact values of ``params``'s :data:`RIGID_FIELDS` (``float.hex``), a cache key."""
    return tuple(float(getattr(params, f)).hex() for f in RIGID_FIELDS)


class LRU:
    """A thread-safe least-recently-used map of at most ``maxsize`` entries.

    Args:
        maxsize: entries kept (an int >= 1); putting one more drops the least recently used.

    Attributes:
        hits, misses: :meth:`get` calls that found their key / did not.
    """

    def __init__(self, maxsize: int):
        if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 1:
            raise InputError(f"maxsize = {maxsize!r} is invalid: must be an integer >= 1")
        self.maxsize = maxsize
        self.hits = self.misses = 0
        self._entries: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        """Forget every entry (and the hit and miss counts)."""
        with self._lock:
            self._entries.clear()
            self.hits = self.misses = 0

    def get(self, key, default=None):
        """The value of ``key`` (now the most recently used), or ``default``.

        Args:
            key: a hashable key.
            default: what to return when ``key`` is not held.
        """
        with self._lock:
            if key in self._entries:
                self._entries.move_to_end(key)
                self.hits += 1
                return self._entries[key]
            self.misses += 1
            return default

    def put(self, key, value) -> None:
        """Hold ``value`` under ``key`` (the most recently used).

        Args:
            key: a hashable key.
            value: the value.
        """
        with self._lock:
            self._entries[key] = value
            self._entries.move_to_end(key)
            while len(self._entries) > self.maxsize:
                self._entries.popitem(last=False)


class ModelCache(LRU):
    """An LRU cache of :class:`BuiltModel` for :func:`pinmm.system.build.build_model`'s
    arguments; :meth:`model` returns a private copy (see the module docstring).

    Args:
        maxsize: models kept (an int >= 1).
    """

    def __init__(self, maxsize: int = MAX_MODELS):
        super().__init__(maxsize)

    def model(self, params: Params, urdf=None, *, joints=DEFAULT_JOINTS,
              end_effector: str = DEFAULT_END_EFFECTOR, axles=DEFAULT_AXLES) -> BuiltModel:
        """What :func:`pinmm.system.build.build_model` returns for these arguments (same
        arguments, same errors), from the cache when it holds them: a BuiltModel whose
        ``model`` is a copy (gravity -params.g along Y [m/s^2]) and whose dicts are new.

        Args:
            params: the physical parameters [SI].
            urdf: path of a URDF file, or None for the URDF generated from ``params``.
            joints, end_effector, axles: the URDF's names (see ``build_model``).
        """
        if not isinstance(params, Params):
            return build_model(params, urdf)  # raises its InputError
        names = check_names(joints, end_effector, axles)
        text = source = None
        if urdf is not None:
            text, source = read_urdf(urdf), str(urdf)
        key = (rigid_key(params), float(params.g).hex(), source, text, names)
        entry = self.get(key)
        if entry is None:
            generated = urdf is None
            if generated:
                text, source = generate_urdf(params), GENERATED
            default = names == (DEFAULT_JOINTS, DEFAULT_END_EFFECTOR, DEFAULT_AXLES)
            entry = build_from_text(params, text, source, joints=names[0],
                                    end_effector=names[1], axles=names[2],
                                    validate=not (generated and default))
            self.put(key, entry)
        return BuiltModel(entry.model.copy(), entry.text, entry.source, dict(entry.names),
                          dict(entry.frame_ids), dict(entry.joint_ids))


#: The process's model cache (used by :class:`pinmm.MobileManipulator`).
MODEL_CACHE = ModelCache()


def cached_model(params: Params, urdf=None, *, joints=DEFAULT_JOINTS,
                 end_effector: str = DEFAULT_END_EFFECTOR, axles=DEFAULT_AXLES) -> BuiltModel:
    """:func:`pinmm.system.build.build_model` through :data:`MODEL_CACHE` (a private copy of
    the model; see :meth:`ModelCache.model`).

    Args:
        params: the physical parameters [SI].
        urdf: path of a URDF file, or None for the URDF generated from ``params``.
        joints, end_effector, axles: the URDF's names (see ``build_model``).
    """
    return MODEL_CACHE.model(params, urdf, joints=joints, end_effector=end_effector, axles=axles)

