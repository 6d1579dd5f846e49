"""
Experiments and the demo: `make demo`, the held-out seed study, the floor, the calibration.

The demo (demo, demo_run, report, figures, provenance, graph_processes) flies every variant
through the simulated graph; the comparison (compare, seed_study, episode_metrics, floor, stats,
tables, findings, calibration, gap_vs_k) and robustness (Monte Carlo over perturbed stands) fly
the batch kernels; gains names the gains file each of them flies. Imports one way: the
experiments use the tuning side (batch_eval's kernels, quad_scenarios), never the reverse.
"""
