"""Names -> entity factories: which hand and which fingertip modules a configuration means.

``HANDS`` and ``FINGERTIPS`` map a configuration's names (``SimConfig.hand``, the values of
``SimConfig.fingertips``) to factories that take the :class:`~handsdk.sim.config.SimConfig`.
An entity file registers itself with a decorator::

    @FINGERTIPS.register("mytip")
    class MyTip(FingertipModule):
        def __init__(self, config: SimConfig) -> None: ...

The first look-up imports every module of :mod:`handsdk.sim.entities`, so a file dropped in
the package is found without a list to edit (see :mod:`handsdk.sim.entities.base`).
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from typing import TYPE_CHECKING, Generic, TypeVar

from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.entities.base import FingertipModule, HandEntity, ScenePart

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

T = TypeVar("T")
Factory = Callable[["SimConfig"], T]
F = TypeVar("F", bound=Callable[..., object])

_discovered = False
_broken: dict[str, str] = {}  # module -> why it did not import


def _discover() -> None:
    """Import every module of this package once, so their decorators run. A module that fails
    to import is remembered, not raised: it breaks only a look-up of a name it may have held."""
    global _discovered
    if _discovered:
        return
    _discovered = True
    package = importlib.import_module("handsdk.sim.entities")
    for module in pkgutil.walk_packages(package.__path__, prefix=f"{package.__name__}."):
        try:
            importlib.import_module(module.name)
        except Exception as error:  # any failure of a plug-in's import: reported with the look-up
            _broken[module.name] = f"{type(error).__name__}: {error}"


class Registry(Generic[T]):
    """One kind of entity by name."""

    def __init__(self, kind: str, config_field: str) -> None:
        self.kind = kind
        self.config_field = config_field
        self._factories: dict[str, Factory[T]] = {}

    def register(self, name: str) -> Callable[[F], F]:
        """Decorator: make ``name`` build the decorated class (or function) from a SimConfig."""

        def add(factory: F) -> F:
            known = self._factories.get(name)
            if known is not None and known is not factory:
                raise ConfigurationError(f"{self.kind} {name!r} is already registered (by {known!r})")
            self._factories[name] = factory  # type: ignore[assignment]
            return factory

        return add

    def unregister(self, name: str) -> None:
        self._factories.pop(name, None)

    def names(self) -> tuple[str, ...]:
        _discover()
        return tuple(sorted(self._factories))

    def create(self, name: str, config: SimConfig) -> T:
        """A new entity ``name`` for ``config``; ConfigurationError naming the known ones if unknown."""
        _discover()
        factory = self._factories.get(name)
        if factory is None:
            broken = "".join(f"; {module} did not import ({why})" for module, why in _broken.items())
            raise ConfigurationError(f"unknown {self.kind} {name!r} in {self.config_field}; known: "
                                     f"{', '.join(self.names())}{broken}")
        return factory(config)


HANDS: Registry[HandEntity] = Registry("hand", "sim.hand")
FINGERTIPS: Registry[FingertipModule] = Registry("fingertip module", "sim.fingertips")
OBJECTS: Registry[ScenePart] = Registry("object", "object")  # free bodies named "object" (roll-stick's)
