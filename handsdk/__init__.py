"""handsdk: an SDK for tactile, dexterous robot hands.

Typed device interfaces (:mod:`handsdk.interfaces`), hardware drivers, MuJoCo and replay backends,
a rig that owns time (:class:`handsdk.rig.Rig`) and skills behind ``reset``/``step``.
"""

__version__ = "0.1.0"
