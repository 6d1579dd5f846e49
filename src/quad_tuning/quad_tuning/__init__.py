"""Grey Wolf Optimizer tuning: the protocol, the batch and graph evaluators, gwo_tuner."""
