"""
Graph evaluator: each candidate flown through the running graph (DESIGN §7).

For every design vector: its controller parameters go to /attitude_controller through the
standard rcl_interfaces SetParameters service, `~/reset` (std_srvs/Trigger) clears controller
and plant, /plant_sim is held with `~/pause` (std_srvs/SetBool) between episodes, the scenario
is played on /attitude_setpoint (stamped schedule) and the cost of Eq. (38) is computed from the
published /attitude with quad_scenarios.metrics (envelope penalty included), exactly as the batch
evaluator computes it in-process. In lockstep the simulator waits for every command; on the
stand (bridge, no pause service) the same code runs in real time. The episode plumbing is
quad_tuning.graph_session.GraphSession.
"""
import numpy as np

from quad_scenarios import metrics


def episode_cost(run, dt):
    """Return J [deg s] (Eq. (38), penalised outside the envelope) of a recorded episode."""
    y = run['r'] - run['err']
    return float(metrics.cost(run['err'], dt, metrics.in_envelope(y, dt)))


class GraphEvaluator:
    """cost(X [N, d]) -> J [N], one episode per candidate on the running graph."""

    accepts_bound = False

    def __init__(self, space, scenario='pulse', node=None, executor=None,
                 controller='/attitude_controller', plant='/plant_sim', timeout_s=300.0,
                 wait_s=30.0):
        """Attach to the graph through `node` (or a node of its own), wait for its services."""
        from .graph_session import GraphSession
        from quad_scenarios.scenario import load_scenario
        self.space = space
        self.scenario = load_scenario(scenario) if isinstance(scenario, str) else scenario
        self._own = None
        if node is None:
            import rclpy
            from rclpy.executors import SingleThreadedExecutor
            context = rclpy.Context()
            rclpy.init(context=context)
            node = rclpy.create_node('gwo_graph_evaluator', context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            self._own = (rclpy, context)
        self.node = node
        self.session = GraphSession(node, executor, controller, plant)
        self.session.wait_for_graph(wait_s)
        self.timeout_s = timeout_s
        self.episodes = 0
        self.retries = 0

    def fly(self, params):
        """
        Fly one episode with `params`; return {'t' [K] s, 'r' [K, 3], 'err' [K, 3]} (rad).

        The episode is GraphSession.run_episode: the K = duration x rate /attitude samples
        after the release of the plant, every one of them (IncompleteEpisode otherwise: a lost
        sample would bias the IAE low).
        """
        run = self._retry(lambda: self.session.run_episode(
            self.scenario, params=params, timeout_s=self.timeout_s, on_retry=self._count_retry))
        err = run['r'] - run['y']
        err[:, 2] = (err[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
        return {'t': run['t'], 'r': run['r'], 'err': err}

    def _count_retry(self, exc):
        self.retries += 1

    def _retry(self, call, attempts=6):
        """Call `call()`, retrying when a service did not answer in time (a busy node)."""
        from .graph_session import GraphError
        for attempt in range(attempts):
            try:
                return call()
            except GraphError as exc:
                if 'did not answer' not in str(exc) or attempt == attempts - 1:
                    raise

    def params_cost(self, params):
        """Fly one full controller parameter dict; return its J [deg s]."""
        run = self.fly(params)
        self.episodes += 1
        return episode_cost(run, self.scenario.dt)

    def __call__(self, X):
        """Return J [N] of design vectors X [N, d], flown one after the other."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return np.array([self.params_cost(self.space.to_params(x)) for x in X])

    def close(self):
        """Destroy the node this evaluator created (if it created one)."""
        if self._own is not None:
            rclpy, context = self._own
            self.node.destroy_node()
            rclpy.shutdown(context=context)
            self._own = None
