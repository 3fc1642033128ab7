"""The conformance kit: one check per interface, run against every backend.

The project's tests run it against the sim, replay and emulator-backed drivers; users run the same
checks against their own hardware with ``handsdk check ...``. Fakes that users need for their own
tests live in :mod:`handsdk.testing.fakes`.
"""
