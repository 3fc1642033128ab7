"""handsdk.models"""
