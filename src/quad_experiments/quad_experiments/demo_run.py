"""
The main job: fly every variant through the simulated graph and write results/demo/.

plant_sim (lockstep) and attitude_controller run as separate processes over DDS; this process
sets each variant through the parameter services, exactly as `ros2 param set
/attitude_controller variant X` does: the controller loads X's gains from its gains_search_path
(config/tuned/X.yaml, else the config/controller preset; quad_attitude_control.gain_sources),
and the demo reports the file it loaded and that file's git commit, saying so when the file on
disk differs from the commit. It plays the scenario on
/attitude_setpoint, records /attitude, /attitude_setpoint, /esc_command, /controller/state into
one MCAP rosbag2 per variant, and writes the Table 5 analog, the figures and the report.
"""
import argparse
import json
import os
import platform
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import yaml

from quad_attitude_control.paths import config_dir
from quad_attitude_control.ros_domain import loopback_transport
from quad_experiments import demo_inputs, figures, provenance, report
from quad_experiments.startup_watch import Ticker
from quad_plant_sim.inputs import InputError, report as input_error
from quad_scenarios.metrics import axis_metrics
from quad_tuning.outputs import load_parameter_file  # noqa: F401 (used by the tests)


def gains_source(gains_file):
    """Return the demo's record of the gains file the controller reported (`gains_file`)."""
    if not gains_file:
        return {'file': None, 'commit': None, 'state': 'none', 'tuned': False}
    path = Path(gains_file)
    path = path if path.is_absolute() else config_dir().parent / path
    source = provenance.git_source(path)
    source['tuned'] = path.resolve().parent == (config_dir() / 'tuned').resolve()
    return source


def describe_source(variant, source):
    """Return the line the demo prints about where a variant's gains came from."""
    if source['file'] is None:
        return f'{variant}: no gains file (the controller kept its values)'
    kind = 'tuned' if source['tuned'] else 'untuned preset: no config/tuned file'
    return f'{variant}: gains from {provenance.describe(source)} [{kind}]'


def run_metrics(run):
    """Return {axis: {iae, mae, rmse}} of one recorded run (Eqs. 40-42, from /attitude)."""
    err = np.angle(np.exp(1j * (run['r'] - run['y'])))
    dt = float(np.median(np.diff(run['t'])))
    m = axis_metrics(err, dt)
    return {axis: {'iae': float(m['iae_deg_s'][i]), 'mae': float(m['mae_deg'][i]),
                   'rmse': float(m['rmse_deg'][i])} for i, axis in enumerate(report.AXES)}


def versions():
    """Return the versions of the packages the numbers depend on."""
    out = {'python': platform.python_version()}
    for dist in ('numpy', 'numba', 'scipy', 'rosbags', 'ros-jazzy-rclpy'):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def ros_value(value):
    """Return a value as a `-p name:=value` literal (YAML: true/false, numbers, strings)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()


# The graph-flown episodes use this noise seed: held out (the tuner never uses it) and the
# first seed of the seed study, so the flown episode is one of the study's rows.
DEMO_SEED = 1000


def start_graph(procs, plant_file, scenario, mode='lockstep', seed=DEMO_SEED, namespace=''):
    """
    Start plant_sim (scenario's plant options, noise seed) and attitude_controller, sim time.

    namespace: e.g. 'stand2' puts both nodes and their topics under /stand2 (the parameter
    file is rewritten for it: quad_plant_sim.sim_graph.namespaced_params_file).
    """
    from quad_plant_sim.sim_graph import namespace_args, namespaced_params_file
    sim = ['-p', 'use_sim_time:=true']
    overrides = [a for k, v in scenario.plant.items() for a in ('-p', f'{k}:={ros_value(v)}')]
    overrides += ['-p', f'sensor.seed:={int(seed)}']
    ns = namespace_args(namespace)
    plant_file = namespaced_params_file(plant_file, namespace, procs.log_dir)
    procs.start('quad_plant_sim', 'plant_sim',
                ['--params-file', str(plant_file), '-p', f'mode:={mode}', *overrides, *ns])
    procs.start('quad_attitude_control', 'controller', [*sim, *ns])


def fly_all(session, scenario, variants, progress_out=sys.stderr):
    """Fly each variant once; return ({variant: run}, {variant: gains source})."""
    runs, sources = {}, {}
    for i, variant in enumerate(variants, 1):
        # The controller loads the variant's gains itself (gains_search_path), as on a switch
        # a user makes with `ros2 param set`; the demo asks it which file that was.
        params = {'variant': variant}
        start = time.monotonic()

        def progress(t_sim, variant=variant, i=i):
            tty = progress_out.isatty()
            if tty or int(t_sim) % 10 == 0:
                head = '\r' if tty else ''
                tail = '' if tty else '\n'
                progress_out.write(f'{head}[{i}/{len(variants)}] {variant:<24} t = '
                                   f'{min(t_sim, scenario.duration_s):4.0f} / '
                                   f'{scenario.duration_s:.0f} s simulated{tail}')
                progress_out.flush()

        runs[variant] = session.run_episode(
            scenario, params=params, progress=progress,
            on_retry=lambda exc: progress_out.write(f'  {exc} Flying it again.\n'))
        reported = session.get_parameters(['variant', 'gains_file'])
        if reported['variant'] != variant:
            raise RuntimeError(f'the controller flies {reported["variant"]}, not {variant}.')
        sources[variant] = gains_source(reported['gains_file'])
        head = '\r' if progress_out.isatty() else ''
        progress_out.write(f'{head}[{i}/{len(variants)}] {variant:<24} done in '
                           f'{time.monotonic() - start:5.1f} s wall; '
                           f'{describe_source(variant, sources[variant]).split(": ", 1)[1]}\n')
    return runs, sources


def write_outputs(out, runs, sources, scenario_name, settings, study=None):
    """
    Write bags, figures, report.json and report.md into `out`; return the metrics.

    `study` (quad_experiments.compare.run) is the held-out seed study whose statistics make the
    report's tables and findings; the graph-flown episodes (one seed) give the figures and bags.
    """
    from quad_experiments import compare
    results = {v: run_metrics(run) for v, run in runs.items()}
    for variant, run in runs.items():
        run['bag'].write(out / 'bags' / variant)
    sc = scenario_name
    figs = {
        f'Attitude tracking on {sc} (Fig. 7)': figures.attitude_tracking(
            runs, out / 'fig7_attitude.png', sc),
        f'Adaptive gains Kp(t), Kd(t) on {sc} (Fig. 8)': figures.adaptive_gains(
            runs, out / 'fig8_adaptive_gains.png', sc),
        f'ESC commands on {sc} (Fig. 10)': figures.esc_commands(runs, out / 'fig10_esc.png', sc),
        f'Tracking errors on {sc} (Fig. 11)': figures.tracking_errors(
            runs, out / 'fig11_errors.png', sc),
    }
    curves = load_convergence(list(runs))
    if curves:
        figs['GWO convergence'] = figures.convergence(curves, out / 'gwo_convergence.png',
                                                      load_refinement(list(curves)))
    settings['gains'] = sources
    seed = settings.get('sensor_seed', DEMO_SEED)
    paper = scenario_name == demo_inputs.PAPER_SCENARIO
    doc = report.write_json(out / 'report.json', results, settings, paper=paper)
    text = report.table_text(results, f'{scenario_name}, the graph-flown episode, noise seed '
                             f'{seed}, one sample', with_paper=paper)
    md = [f'# Demo report: {scenario_name}', '']
    if study is not None:
        findings = study['findings']
        n = len(study['settings']['seeds'])
        doc['seed_study'] = study
        doc['graph_episode_note'] = (f'variants.* are one graph-flown episode (noise seed '
                                     f'{seed}); seed_study holds the statistics')
        (out / 'report.json').write_text(json.dumps(doc, indent=2, sort_keys=True,
                                                    default=str) + '\n')
        md += [f'The tables and findings below come from the seed study: every variant over {n} '
               f"held-out noise seeds, {study['settings']['seed_range']}, through the batch "
               'evaluator\'s kernels (bit-identical to the graph). The figures and bags are the '
               f'graph-flown episodes (lockstep plant_sim + attitude_controller) on noise seed '
               f'{seed}, one of those held-out seeds; their single-episode table is at the end.',
               '', '## Findings (paired Wilcoxon signed-rank tests, p < 0.05)', '']
        tables = compare.tables.markdown(study['summary'], compare.gains_labels(study))
        md += [f'- {f}' for f in findings] + ['', '## Seed study', '', tables]
        if study.get('scope'):
            md += ['', compare.scope_report.markdown(study['scope'])]
    else:
        findings = report.ordering_findings(results) if paper else []
        md += ['## Findings (one episode: no statistics)', ''] + [f'- {f}' for f in findings]
    md += ['', '## Gains', '']
    md += [f'- {describe_source(v, s)}' for v, s in sources.items()] + ['', '## Figures', '']
    md += [f'### {title}\n\n![{title}]({Path(p).name})\n' for title, p in figs.items()]
    md += ['## The graph-flown episode (one seed; not the comparison)', '', '```', text, '```',
           '']
    md += ['## Settings', '', '```json', json.dumps(settings, indent=2, default=str), '```']
    (out / 'report.md').write_text('\n'.join(md) + '\n')
    return results, text, findings


def load_convergence(variants):
    """Return {variant: (it, median, q25, q75)} from config/tuned/<v>.curves.csv, if any."""
    curves = {}
    for variant in variants:
        path = config_dir() / 'tuned' / f'{variant}.curves.csv'
        if not path.exists():
            continue
        data = np.genfromtxt(path, delimiter=',', names=True)
        cols = data.dtype.names
        try:
            curves[variant] = tuple(data[c] for c in ('iteration', 'median', 'q25', 'q75'))
        except ValueError:
            print(f'{path}: unexpected columns {cols}; convergence curve skipped.',
                  file=sys.stderr)
    return curves


def load_refinement(variants):
    """Return {variant: {gwo_best, refined}} from config/tuned/summary.json (see convergence)."""
    path = config_dir() / 'tuned' / 'summary.json'
    try:
        summary = json.loads(path.read_text())['variants']
    except (OSError, ValueError, KeyError):
        return {}
    out = {}
    for variant in variants:
        s = summary.get(variant, {})
        refined = (s.get('chosen') or {}).get('train_cost')
        if refined is not None and s.get('best') is not None:
            out[variant] = {'gwo_best': float(s['best']), 'refined': float(refined)}
    return out


def wait_for_graph(session, procs, timeout_s=900.0, progress_out=sys.stderr):
    """
    Wait for plant_sim and the controller, saying why when it takes long.

    A first run compiles their numba kernels before they offer their services: minutes on two
    busy cores, seconds once cached. A node that exits meanwhile ends the wait with its log.
    """
    from quad_tuning.graph_session import GraphError
    start = time.monotonic()
    ticker = None
    logs = {'plant_sim': procs.log_dir / 'plant_sim.log',
            'attitude_controller': procs.log_dir / 'controller.log'}
    try:
        while True:
            try:
                session.wait_for_graph(timeout_s=2.0)
                return
            except GraphError:
                procs.check_alive()
                if time.monotonic() - start > timeout_s:
                    raise
                if ticker is None:
                    progress_out.write('Waiting for plant_sim and attitude_controller: a first '
                                       'run compiles their numba kernels (minutes on 2 cores; '
                                       'cached afterwards).\n')
                    ticker = Ticker(progress_out, logs, start=start)
                ticker.tick()
    finally:
        if ticker is not None:
            ticker.done()


def parse_args(argv):
    """Parse the demo's options."""
    parser = argparse.ArgumentParser(prog='make demo', description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='pulse')
    parser.add_argument('--variants', default=','.join(report.ALL_VARIANTS))
    parser.add_argument('--out', type=Path, default=None,
                        help='default: results/demo for pulse, results/demo-<scenario> for '
                             'another; what an earlier run wrote there is removed first')
    parser.add_argument('--plant-params', type=Path, default=None,
                        help='default: config/plant_sim.yaml')
    parser.add_argument('--namespace', default='',
                        help='run the graph under this ROS namespace (e.g. stand2)')
    parser.add_argument('--seeds', type=int, default=30,
                        help='held-out noise seeds of the seed study (0: none)')
    parser.add_argument('--no-floor', action='store_true', help='skip the floor')
    args = parser.parse_args(argv)
    if args.seeds == 1 or args.seeds < 0:
        parser.error('--seeds must be 0 (no study) or at least 2 (30 recommended).')
    return args


def seed_study(args, variants, plant_file):
    """Return the held-out seed study of the variants (quad_experiments.compare.run), or None."""
    if args.seeds == 0 or len(variants) < 2:
        return None
    from quad_experiments import compare
    print(f'Seed study: {len(variants)} variants x {args.seeds} held-out seeds (batch kernels)',
          file=sys.stderr)
    return compare.run(args.scenario, variants, args.seeds, plant_file=plant_file,
                       with_floor=not args.no_floor)


def run_demo(argv):
    """Run the demo end to end; return the exit status."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from quad_experiments.graph_processes import GraphProcesses
    from quad_tuning.graph_session import GraphError, GraphSession

    args = parse_args(argv)
    try:
        variants, scenario, plant_file, args.namespace = demo_inputs.check(args)
        out = demo_inputs.clean_out(args.out or demo_inputs.default_out(args.scenario))
    except InputError as exc:
        return input_error('make demo', exc)
    label = demo_inputs.scenario_label(args.scenario)
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    loopback_transport()
    started = time.monotonic()
    procs = GraphProcesses(out / 'logs')
    rclpy.init()
    node = rclpy.create_node('demo_report', namespace='/' + args.namespace.strip('/'))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        print(f'Starting plant_sim (lockstep) + attitude_controller; scenario {args.scenario}, '
              f'{scenario.duration_s:.0f} s; variants {", ".join(variants)}', file=sys.stderr)
        start_graph(procs, plant_file, scenario, namespace=args.namespace)
        session = GraphSession(node, executor)
        wait_for_graph(session, procs)
        runs, sources = fly_all(session, scenario, variants)
        procs.check_alive()
    except (GraphError, RuntimeError, FileNotFoundError, ValueError) as exc:
        print(f'make demo failed: {exc}', file=sys.stderr)
        return 1
    finally:
        procs.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    settings = {'scenario': args.scenario, 'duration_s': scenario.duration_s,
                'rate_hz': scenario.rate_hz, 'plant_params': str(plant_file),
                'mode': 'lockstep', 'domain_id': os.environ['ROS_DOMAIN_ID'],
                'sensor_seed': DEMO_SEED, 'versions': versions(),
                'machine': platform.platform(), 'code': provenance.code_version()}
    study = seed_study(args, variants, plant_file)
    results, text, findings = write_outputs(out, runs, sources, label, settings, study)
    print(text)
    print()
    if study is not None:
        from quad_experiments import compare
        print(compare.markdown(study))
    else:
        for finding in findings:
            print(finding)
    print()
    for variant, source in sources.items():
        print(describe_source(variant, source))
    print(f'\nWrote {out}/report.md, report.json, figures and bags/ '
          f'in {time.monotonic() - started:.0f} s.')
    return 0
