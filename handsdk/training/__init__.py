"""handsdk.training"""
