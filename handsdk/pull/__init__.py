"""Seed 004 on the TWENDY-ONE: sensor prediction, grasp-stability evaluation, planning (issue 44).

* :mod:`~handsdk.pull.tasks`: the two motions (the roll, the pull), their postures and judges;
* :mod:`~handsdk.pull.touch`: the 7 motor angles and the 14-value touch state of an observation;
* :mod:`~handsdk.pull.demonstrations`: glove-driven trials, successful and failed, as arrays;
* :mod:`~handsdk.pull.forward_model`: h(t+1) = f(theta(t), theta(t+1), h(t)), run recurrently;
* :mod:`~handsdk.pull.kinematics`: the batched kinematic model of index and thumb;
* :mod:`~handsdk.pull.stability`: the threshold evaluator (Sec. IV) and Table I's features;
* :mod:`~handsdk.pull.svm`: the RBF-SVM evaluator with backward elimination (Sec. V);
* :mod:`~handsdk.pull.planner`: the search over the 3^7 successors (Sec. VI-B).

The skill is :class:`handsdk.skills.pull.Pull`.
"""
