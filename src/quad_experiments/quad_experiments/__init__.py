"""
Experiments: the held-out seed study, the floor, the comparison and the noise calibration.

Imports one way: experiments use the tuning side (batch_eval's kernels, scenarios, metrics),
never the reverse.
"""
