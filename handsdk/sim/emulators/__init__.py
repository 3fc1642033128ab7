"""handsdk.sim.emulators"""
