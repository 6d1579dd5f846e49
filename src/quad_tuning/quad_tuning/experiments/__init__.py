"""Experiments on the tuned controllers: long runs, seed studies, the floor, calibration."""
