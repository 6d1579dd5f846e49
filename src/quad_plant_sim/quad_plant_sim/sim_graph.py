"""
sim_graph: start the simulated graph (plant_sim + attitude_controller + setpoint_player).

One command on a machine without `ros2 launch`: each node is its own process with its parameter
file; Ctrl-C (or SIGTERM) stops them all, and if one exits the others are stopped too.

    ros2 run quad_plant_sim sim_graph --mode lockstep --variant adaptive_it2_nl_fopid

A `--params-file`'s variant wins unless `--variant` is given. `--no-player` starts plant_sim and
the controller only, the graph `gwo_tuner -p evaluator:=graph` flies its candidates through.

`--namespace stand2` puts the three nodes and all their topics and services under /stand2
(`-r __ns:=/stand2`; the parameter files are rewritten so their node keys match) and gives the
graph its own simulated time on /stand2/clock (`-r /clock:=/stand2/clock` on every node), so
two stands' graphs, real time or lockstep, run side by side on one ROS domain.

`--rt-priority N` runs plant_sim and the controller on SCHED_FIFO priority N (QUAD_RT_PRIORITY,
see quad_attitude_control.spinning): on a loaded machine it keeps the real-time loop's jitter and
latency at their unloaded values.
"""
import argparse
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import yaml

from quad_attitude_control.paths import config_dir
from quad_plant_sim import inputs


def _executable(package, name):
    prefix = Path(sys.prefix)
    for base in [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(':') if p]:
        path = base / 'lib' / package / name
        if path.exists():
            return str(path)
    found = shutil.which(name)
    if found:
        return found
    raise FileNotFoundError(f'{package}/{name} is not installed (looked in AMENT_PREFIX_PATH '
                            f'and {prefix}); run `colcon build --symlink-install` first.')


def namespace_args(namespace):
    """
    Return the ROS arguments that put a node under `namespace` ([] for the root).

    Besides the namespace, /clock is remapped to /<namespace>/clock: /clock is absolute (rclpy's
    time source reads it by that name), so two lockstep graphs under two namespaces shared it
    and a node with use_sim_time took whichever plant's time came last (stand2's setpoints
    were stamped in stand1's time). Remapped on every node of the graph (plant_sim publishes it,
    the controller and the player read it), each graph has its own simulated time.
    """
    ns = namespace.strip('/')
    return ['-r', f'__ns:=/{ns}', '-r', f'/clock:=/{ns}/clock'] if ns else []


def namespaced_params_file(path, namespace, out_dir=None):
    """
    Return a parameter file whose node keys match the nodes under `namespace`.

    A key `plant_sim:` applies only to /plant_sim; under -r __ns:=/stand2 the node is
    /stand2/plant_sim, so the keys are rewritten to `/stand2/plant_sim` (keys that start
    with '/', such as `/**`, are kept). Returns `path` itself for the root namespace.
    """
    ns = namespace.strip('/')
    if not ns or path is None:
        return path
    doc = yaml.safe_load(Path(path).read_text()) or {}
    doc = {(k if str(k).startswith('/') else f'/{ns}/{k}'): v for k, v in doc.items()}
    out_dir = Path(out_dir) if out_dir else Path(tempfile.mkdtemp(prefix='sim_graph_'))
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / f'{ns.replace("/", "_")}.{Path(path).name}'
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


def build_commands(mode, variant, scenario, params_file, plant_file, player=True, namespace=''):
    """
    Return [(label, argv)] of the processes of the simulated graph.

    `variant` None leaves the variant to the parameter file (or the controller's default); a
    name is placed after the file on the controller's command line, so it wins over the file.
    `player` False leaves out setpoint_player (a client such as gwo_tuner plays the scenario).
    `namespace` puts every node under it (the parameter files' node keys rewritten to match).
    """
    sim = ['-p', 'use_sim_time:=true'] if mode == 'lockstep' else []
    ns = namespace_args(namespace)
    params_file = namespaced_params_file(params_file, namespace)
    plant_file = namespaced_params_file(plant_file, namespace)
    ctrl = ['--ros-args', *ns]
    if params_file:
        ctrl += ['--params-file', str(params_file)]
    if variant:
        ctrl += ['-p', f'variant:={variant}']
    ctrl += sim
    commands = [
        ('plant_sim', [_executable('quad_plant_sim', 'plant_sim'), '--ros-args',
                       '--params-file', str(plant_file), '-p', f'mode:={mode}', *ns]),
        ('attitude_controller', [_executable('quad_attitude_control', 'controller'), *ctrl]),
        # Lockstep runs up to ~100x real time: 10 s of simulated hover (>= 0.1 s of wall time)
        # before the scenario lets the player's whole schedule reach the controller first.
        ('setpoint_player', [_executable('quad_scenarios', 'setpoint_player'), '--ros-args',
                             '-p', f'scenario:={scenario}', *sim, *ns,
                             *(['-p', 'start_delay_s:=10.0'] if mode == 'lockstep' else [])]),
    ]
    return commands if player else commands[:2]


def _parse(argv):
    parser = argparse.ArgumentParser(prog='sim_graph', description=__doc__.split('\n')[1])
    parser.add_argument('--mode', choices=('realtime', 'lockstep'), default='realtime')
    parser.add_argument('--variant', default=None,
                        help='controller variant (it2_fopid, it2_nl_fopid, adaptive_it2_fopid, '
                             'adaptive_it2_nl_fopid, pid); wins over the --params-file variant '
                             '(default: the file\'s variant, else the controller\'s default)')
    parser.add_argument('--scenario', default='pulse', help='scenario name or YAML path')
    parser.add_argument('--params-file', default=None,
                        help='controller parameter file (default: the controller defaults)')
    parser.add_argument('--plant-file', default=None,
                        help='plant parameter file (default: config/plant_sim.yaml)')
    parser.add_argument('--no-player', action='store_true',
                        help='start plant_sim and the controller only (for a client that plays '
                             'the scenario itself: gwo_tuner -p evaluator:=graph)')
    parser.add_argument('--namespace', default='',
                        help='ROS namespace of the whole graph, e.g. stand2 (default: none)')
    parser.add_argument('--rt-priority', type=int, default=0,
                        help='SCHED_FIFO priority 1-99 of plant_sim and the controller '
                             '(default 0: normal scheduling)')
    return parser.parse_args(argv)


def _stop(procs):
    for _, p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + 5.0
    for _, p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def check_inputs(args):
    """Return the plant file after checking every option (InputError: one sentence)."""
    plant_file = inputs.plant_file(args.plant_file or config_dir() / 'plant_sim.yaml',
                                   '--plant-file')
    if args.params_file:
        inputs.gains_file(args.params_file, '--params-file')
    if args.variant is not None:
        inputs.variants(args.variant, '--variant', minimum=1)
        if ',' in args.variant:
            raise inputs.InputError('--variant takes one variant, not a list.')
    if not args.no_player:
        inputs.scenario_file(args.scenario, config_dir() / 'scenarios')
    inputs.namespace(args.namespace)
    if not 0 <= args.rt_priority <= 99:
        raise inputs.InputError(f'--rt-priority must be 0-99, got {args.rt_priority}.')
    return plant_file


def summary(procs, started, interrupted):
    """Return (exit status, the closing line): 0 after Ctrl-C with every node running."""
    died = [(label, p.returncode) for label, p in procs if p.returncode not in (None, 0)
            and not (interrupted and p.returncode in (-signal.SIGINT, -signal.SIGKILL))]
    minutes, seconds = divmod(int(time.monotonic() - started), 60)
    ran = f'sim_graph: the graph ran {minutes}:{seconds:02d} wall'
    if died and not interrupted:
        names = ', '.join(f'{label} (code {code})' for label, code in died)
        return 1, f'{ran}; {names} failed, so the others were stopped: exit 1 (see its log above).'
    if not interrupted:
        return 1, f'{ran}; a node exited on its own, so the others were stopped: exit 1.'
    return 0, f'{ran}; stopped on request, {len(procs)} nodes ended.'


def main(argv=None):
    """Start the graph, wait until Ctrl-C or a process exits, then stop everything."""
    args = _parse(sys.argv[1:] if argv is None else argv)
    try:
        plant_file = check_inputs(args)
        commands = build_commands(args.mode, args.variant, args.scenario, args.params_file,
                                  plant_file, player=not args.no_player,
                                  namespace=args.namespace)
    except inputs.InputError as exc:
        return inputs.report('sim_graph', exc)
    except FileNotFoundError as exc:
        print(f'sim_graph: {exc}', file=sys.stderr)
        return 2
    rt_env = dict(os.environ, QUAD_RT_PRIORITY=str(args.rt_priority))
    procs = []
    started = time.monotonic()
    interrupted = False
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    # A shell starts a background job with SIGINT ignored, and Python keeps it so: take it back,
    # or `kill -INT` would leave the three nodes running once this process is killed.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        for label, argv_ in commands:
            env = rt_env if args.rt_priority and label != 'setpoint_player' else None
            procs.append((label, subprocess.Popen(argv_, start_new_session=True, env=env)))
            print(f'sim_graph: started {label} (pid {procs[-1][1].pid}): {" ".join(argv_)}',
                  flush=True)
        while all(p.poll() is None for _, p in procs):
            time.sleep(0.2)
        for label, p in procs:
            if p.poll() is not None:
                print(f'sim_graph: {label} exited with code {p.returncode}; stopping the rest.',
                      flush=True)
    except KeyboardInterrupt:
        interrupted = True
        print('sim_graph: stopping', flush=True)
    finally:
        _stop(procs)
    status, line = summary(procs, started, interrupted)
    print(line, flush=True)
    return status


if __name__ == '__main__':
    sys.exit(main())
