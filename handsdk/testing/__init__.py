"""handsdk.testing"""
