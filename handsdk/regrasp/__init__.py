"""Seed 000's regrasp, learned: demonstrations by the glove, the object's size from the grasp, the
feedforward controller, the stacked autoencoder and the PCA baseline (issue 43).

The motion (seed 000 Fig. 3): the object moves from the bottom of the index fingertip to its side,
the fingertips from a vertical to a horizontal line. The skill is :class:`handsdk.skills.regrasp.Regrasp`.
"""
