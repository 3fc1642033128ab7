"""handsdk.drivers"""
