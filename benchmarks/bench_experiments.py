"""
Experiments benchmarks: the time of the held-out seed study that `make demo` runs.

    python benchmarks/bench_experiments.py --out results/bench_experiments.json [--quick]
Figures (flat JSON, see docs/TEAM_NOTES.md): compare_seed_study_s (5 variants x 30 held-out
seeds + the noise-free episodes through quad_experiments.episode_metrics, statistics included, no
floor; median of runs after a warm-up), compare_cached_floor_s (the floor read from its cache
and evaluated on the 30 seeds), and episode_metrics_over_costs (the seed study's loop against
the tuner's episode_costs on the same 60 episodes: what the extra per-axis bookkeeping costs; the
tuner's path itself is unchanged). Each printout carries the load average and the steal.
"""
import os
from pathlib import Path
import sys

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'benchmarks'))

from benchlib import StealMeter, emit, figure, median_time_s, parse_args  # noqa: E402


def main():
    """Measure and print the figures."""
    args = parse_args(__doc__.strip().splitlines()[0])
    from quad_attitude_control import packing
    from quad_experiments import compare, floor, gains, seed_study
    from quad_tuning import batch_eval
    repeats = 1 if args.quick else 3
    quiet = open(os.devnull, 'w')
    figs = {}
    with StealMeter() as steal:
        t = median_time_s(lambda: compare.run(with_floor=False, progress=quiet), repeats)
    print(f'seed study: {t:.2f} s, load {os.getloadavg()[0]:.2f}, {steal.label()}')
    figs['compare_seed_study_s'] = figure(t, 's', '< 30 (make demo < 180 s)', repeats)
    study = seed_study.SeedStudy('pulse')
    with StealMeter() as steal:
        t = median_time_s(lambda: floor.floor(study.scenario, study.params, study.seeds,
                                              progress=quiet), repeats)
    print(f'cached floor: {t:.2f} s, load {os.getloadavg()[0]:.2f}, {steal.label()}')
    figs['compare_cached_floor_s'] = figure(t, 's', '< 10', repeats)
    params = gains.gains('it2_fopid')[0]
    params.pop('variant', None)
    params['rate_hz'] = study.scenario.rate_hz
    vid, P1 = packing.pack_params('it2_fopid', params)
    sixty = seed_study.SeedStudy('pulse', seeds=seed_study.held_out_seeds(60))
    P = np.repeat(P1, 60, axis=0)
    ep = batch_eval.Episodes('pulse')
    with StealMeter() as steal:
        t_metrics = median_time_s(lambda: sixty.fly(vid, P, sixty.stands), repeats + 2)
        t_costs = median_time_s(lambda: ep.costs(vid, P), repeats + 2)
    print(f'episode_metrics {t_metrics * 1e3:.1f} ms vs episode_costs {t_costs * 1e3:.1f} ms '
          f'(60 episodes), load {os.getloadavg()[0]:.2f}, {steal.label()}')
    figs['episode_metrics_over_costs'] = figure(t_metrics / t_costs, 'ratio', 'informative',
                                                repeats + 2)
    emit(figs, args.out)


if __name__ == '__main__':
    main()
