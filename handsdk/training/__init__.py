"""Training loops for the learned controllers: presets, batching, ``fit``, episodes to datasets."""

from handsdk.extras import missing_extra

try:
    import torch  # noqa: F401  (every module here needs it: say which extra installs it)
except ModuleNotFoundError as err:
    raise missing_extra("torch", "training runs") from err
