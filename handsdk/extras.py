"""The optional parts of handsdk and the pip extras that install them.

A robot PC needs only ``pip install handsdk``: the drivers, the interfaces, the MuJoCo world,
recording and replay, ``handsdk devices``/``check``/``emulate``/``record`` with a controller
that learns nothing. The rest comes with an extra (``pyproject.toml``'s
``[project.optional-dependencies]``), and a feature whose package is missing says which one::

    pip install 'handsdk[learn]'   # torch: the learned controllers, training, datasets
    pip install 'handsdk[gym]'     # gymnasium: handsdk.gym's environments
    pip install 'handsdk[viz]'     # rerun-sdk: live viewing
    pip install 'handsdk[scale]'   # ray: sweeps over many workers
    pip install 'handsdk[export]'  # pyarrow, av: LeRobot dataset export
    pip install 'handsdk[all]'     # all of them
"""

from __future__ import annotations

from handsdk.interfaces.errors import ConfigurationError

# import name -> (distribution, extra)
EXTRAS: dict[str, tuple[str, str]] = {
    "torch": ("torch", "learn"),
    "gymnasium": ("gymnasium", "gym"),
    "rerun": ("rerun-sdk", "viz"),
    "ray": ("ray", "scale"),
    "pyarrow": ("pyarrow", "export"),
    "av": ("av", "export"),
}


def missing_extra(module: str, feature: str) -> ConfigurationError:
    """The error for ``feature`` when ``module`` (a key of :data:`EXTRAS`) is not installed."""
    distribution, extra = EXTRAS[module]
    return ConfigurationError(f"{feature} need {distribution}, which is not installed: pip install 'handsdk[{extra}]'")
