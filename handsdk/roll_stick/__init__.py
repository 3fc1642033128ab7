"""Seed 003's stick roller: an Allegro index and a Digit-tipped thumb roll a stick to a contact goal.

``scene`` (the MuJoCo scene), ``actions`` (the kinematic action filter), ``data`` (random-action
transitions), ``model`` and ``weights`` (the 16-MLP dynamics ensemble), ``choice`` and
``planner`` (choosing actions through it), ``evaluation`` (the seed's protocols), ``can_loop``
(the skill over the CAN and Digit drivers and their emulators). The skill is
:class:`handsdk.skills.roll_stick.RollStick`.
"""
