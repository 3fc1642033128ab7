"""handsdk.sim.entities"""
