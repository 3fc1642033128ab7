"""handsdk.sim"""
