"""Training loops for the learned controllers: presets, batching, ``fit``, episodes to datasets."""
