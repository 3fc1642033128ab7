"""handsdk.replay"""
