"""Grey Wolf Optimizer tuning, scenarios, metrics and reports."""
