"""The parts of the MuJoCo world: hands, fingertip modules, the table, objects, the stage.

:mod:`~handsdk.sim.entities.base` says what a part declares and how to add one;
:mod:`~handsdk.sim.entities.registry` maps configuration names to parts.
"""
