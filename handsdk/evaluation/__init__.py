"""handsdk.evaluation"""
