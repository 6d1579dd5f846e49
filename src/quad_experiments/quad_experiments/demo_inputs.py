"""
The demo's inputs, checked before anything starts, and its output folder, cleaned of old runs.

Every mistake a user can make on the command line (a mistyped scenario or variant, a missing or
malformed plant file, a variant without gains, a bad namespace) ends the demo before the first
flight with one sentence (quad_plant_sim.inputs.InputError); no traceback, nothing flown.
"""
import shutil
from pathlib import Path

from quad_attitude_control import gain_sources
from quad_attitude_control.paths import config_dir, results_dir
from quad_plant_sim import inputs
from quad_scenarios.scenario import ScenarioError, load_scenario

# The scenario of the paper's Table 5 (its HIL pulse test): the paper's numbers apply to it only.
PAPER_SCENARIO = 'pulse'
# What a demo run writes into its folder; a new run removes these first (nothing else).
PRODUCTS = ('bags', 'logs', 'report.md', 'report.json', 'fig7_attitude.png',
            'fig8_adaptive_gains.png', 'fig10_esc.png', 'fig11_errors.png',
            'gwo_convergence.png')


def scenario_label(name_or_path):
    """Return the name a scenario is reported under (a path's file stem)."""
    p = Path(str(name_or_path))
    return p.stem if p.suffix in ('.yaml', '.yml') else str(name_or_path)


def default_out(scenario):
    """Return results/demo for the paper's scenario, results/demo-<scenario> for any other."""
    label = scenario_label(scenario)
    return results_dir() / ('demo' if label == PAPER_SCENARIO else f'demo-{label}')


def check(args):
    """
    Return (variants, scenario, plant_file, namespace) of the parsed options, or raise InputError.

    Checks each variant's name and that the controller will find its gains (config/tuned, else
    the config/controller preset: gain_sources.load, the node's own loader).
    """
    variants = inputs.variants(args.variants)
    for variant in variants:
        try:
            gain_sources.load(variant, gain_sources.DEFAULT_SEARCH_PATH)
        except gain_sources.GainsError as exc:
            raise inputs.InputError(f'--variants: {exc}') from None
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        raise inputs.InputError(f'--scenario: {exc}') from None
    plant = inputs.plant_file(args.plant_params or config_dir() / 'plant_sim.yaml')
    namespace = inputs.namespace(args.namespace)
    return variants, scenario, plant, namespace


def clean_out(out):
    """Create `out` and remove what an earlier demo run wrote there (PRODUCTS only)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise inputs.InputError(f'--out: {out} is a file; pass a folder.')
    out.mkdir(parents=True, exist_ok=True)
    for name in PRODUCTS:
        path = out / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    return out
