"""
What a tuning study writes: tuned parameter files, statistics, convergence curves, Wilcoxon.

Per variant, in the output folder (default config/tuned/):
- ``<variant>.yaml``: ``attitude_controller: ros__parameters:`` with the best run's parameters,
  loadable as is by the controller node (``--params-file``);
- ``<variant>.summary.json``: best, worst, mean, std, median of the runs' best costs (Eq. (38)),
  and each run's seed (entropy, spawn key) and best vector;
- ``<variant>.curves.csv`` / ``.png``: best-so-far cost per iteration, median and IQR over runs.
Across variants, ``summary.json``: the statistics of every variant and the two-sided Wilcoxon
rank-sum p-values (scipy.stats.ranksums) between the best costs of every pair of variants.
"""
import csv
import json
from pathlib import Path

import numpy as np
import yaml
from scipy.stats import ranksums

NODE_NAME = 'attitude_controller'


def _plain(value):
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, (np.integer, int)) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [float(v) for v in value]
    return value


def flatten(tree, prefix=''):
    """Return a nested parameter mapping as flat dotted names (ROS parameter file semantics)."""
    flat = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def load_parameter_file(path, node=NODE_NAME):
    """Return the flat parameters of `node` in a ROS parameter file (`node: ros__parameters:`)."""
    doc = yaml.safe_load(Path(path).read_text()) or {}
    for key in (node, '/' + node, '/**'):
        if isinstance(doc.get(key), dict) and 'ros__parameters' in doc[key]:
            return flatten(doc[key]['ros__parameters'])
    raise ValueError(f'{path} has no `{node}: ros__parameters:` section.')


def write_parameter_file(path, params, header=''):
    """Write `params` (flat dotted names, as config/controller) under `attitude_controller:`."""
    body = {NODE_NAME: {'ros__parameters': {k: _plain(v) for k, v in params.items()}}}
    text = ''.join(f'# {line}\n' for line in header.splitlines())
    text += yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=99)
    Path(path).write_text(text)


def statistics(costs):
    """Return best, worst, mean, std (sample, ddof=1), median of the runs' best costs."""
    c = np.asarray(costs, dtype=float)
    return {'best': float(c.min()), 'worst': float(c.max()), 'mean': float(c.mean()),
            'std': float(c.std(ddof=1)) if c.size > 1 else 0.0, 'median': float(np.median(c)),
            'runs': int(c.size)}


def curve_table(curves):
    """Return (median, q25, q75) over runs of the best-so-far curves [R, T]."""
    q25, med, q75 = np.percentile(np.asarray(curves, dtype=float), [25, 50, 75], axis=0)
    return med, q25, q75


def write_curves_csv(path, curves, agents):
    """Write iteration, evaluations, median, q25, q75 and every run's best-so-far cost."""
    med, q25, q75 = curve_table(curves)
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['iteration', 'evaluations_per_run', 'median', 'q25', 'q75']
                   + [f'run_{r}' for r in range(curves.shape[0])])
        for t in range(curves.shape[1]):
            w.writerow([t + 1, (t + 1) * agents, f'{med[t]:.9g}', f'{q25[t]:.9g}',
                        f'{q75[t]:.9g}'] + [f'{v:.9g}' for v in curves[:, t]])


def plot_curves(path, curves_by_variant, title):
    """Plot median best-so-far cost per iteration with the IQR band, one line per variant."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for variant, curves in curves_by_variant.items():
        med, q25, q75 = curve_table(curves)
        t = np.arange(1, med.size + 1)
        line, = ax.plot(t, med, label=f'{variant} (median)')
        ax.fill_between(t, q25, q75, color=line.get_color(), alpha=0.25, linewidth=0)
    ax.set_xlabel('iteration')
    ax.set_ylabel('best-so-far cost J, Eq. (38) [deg s]')
    ax.set_yscale('log')
    ax.set_title(title)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def wilcoxon_table(costs_by_variant):
    """Return {a: {b: p}}: two-sided Wilcoxon rank-sum p-values of the runs' best costs."""
    names = list(costs_by_variant)
    table = {}
    for a in names:
        table[a] = {}
        for b in names:
            if a == b:
                continue
            table[a][b] = float(ranksums(costs_by_variant[a], costs_by_variant[b]).pvalue)
    return table


def write_json(path, data):
    """Write `data` as indented JSON."""
    Path(path).write_text(json.dumps(data, indent=2, sort_keys=False) + '\n')
