"""handsdk.skills"""
