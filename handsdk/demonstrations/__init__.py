"""Demonstrations for training, generated in simulation: the demonstrators
(:mod:`~handsdk.demonstrations.demonstrator`), collecting their episodes
(:mod:`~handsdk.demonstrations.collect`), DAgger rollouts of a learner labelled by an expert
(:mod:`~handsdk.demonstrations.dagger`), and the ceiling of cloning them
(:mod:`~handsdk.demonstrations.ceiling`: the demonstrations' corrections applied at the true
offset, the bound no clone of them passes)."""
