"""handsdk.data"""
