"""handsdk.cli"""
