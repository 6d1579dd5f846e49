"""
Graph evaluator: each candidate flown through the running graph (DESIGN §7).

For every design vector: its controller parameters go to /attitude_controller through the
standard rcl_interfaces SetParameters service, `~/reset` (std_srvs/Trigger) clears controller
and plant, /plant_sim is held with `~/pause` (std_srvs/SetBool) between episodes, the scenario
is played on /attitude_setpoint (stamped schedule) and the cost of Eq. (38) is computed from the
published /attitude with quad_tuning.metrics (envelope penalty included), exactly as the batch
evaluator computes it in-process. In lockstep the simulator waits for every command; on the
stand (bridge, no pause service) the same code runs in real time. The episode plumbing is
quad_tuning.graph_session.GraphSession.
"""
import numpy as np

from . import metrics


def episode_cost(run, dt):
    """Return J [deg s] (Eq. (38), penalised outside the envelope) of a recorded episode."""
    y = run['r'] - run['err']
    return float(metrics.cost(run['err'], dt, metrics.in_envelope(y, dt)))


class AttitudeLog:
    """
    Every /attitude sample by stamp (deep best-effort subscription, tiny callback).

    /attitude is best effort (sensor data QoS), so a sample can be lost on the way to this
    process; the controller's reliable /controller/state carries the error e = r - y it
    computed from that very sample, which fills such a gap (counted in `recovered`).
    """

    def __init__(self, node, depth=4000):
        """Subscribe /attitude and /controller/state on `node`."""
        from quad_attitude_control import interface as itf
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu, JointState
        self.itf = itf
        self.samples, self.errors = {}, {}
        self.active = False
        self.recovered = 0
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(Imu, itf.ATTITUDE_TOPIC, self._on_attitude, qos)
        node.create_subscription(JointState, itf.STATE_TOPIC, self._on_state, QoSProfile(
            depth=depth, reliability=ReliabilityPolicy.RELIABLE))
        self._e_index = None

    def clear(self):
        """Forget the recorded samples."""
        self.samples.clear()
        self.errors.clear()

    def _on_attitude(self, msg):
        if self.active:
            q = msg.orientation
            self.samples[self.itf.stamp_to_ns(msg.header.stamp)] = (q.x, q.y, q.z, q.w)

    def _on_state(self, msg):
        if not self.active:
            return
        if self._e_index is None:
            names = list(msg.name)
            self._e_index = [names.index(f'{a}.e') for a in ('roll', 'pitch', 'yaw')]
        p = msg.position
        self.errors[self.itf.stamp_to_ns(msg.header.stamp)] = tuple(p[i] for i in self._e_index)

    def has(self, stamp_ns):
        """Return True if the sample at stamp_ns is known (from /attitude or the state)."""
        return stamp_ns in self.samples or stamp_ns in self.errors

    def error(self, stamps_ns, r):
        """Return e = r - y [K, 3] [rad] (yaw wrapped) at the stamps; NaN where unknown."""
        e = np.full((len(stamps_ns), 3), np.nan)
        for k, s in enumerate(stamps_ns):
            if s in self.samples:
                e[k] = r[k] - np.array(self.itf.quaternion_to_euler(*self.samples[s]))
            elif s in self.errors:
                e[k] = self.errors[s]
                self.recovered += 1
        e[:, 2] = (e[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
        return e


class GraphEvaluator:
    """cost(X [N, d]) -> J [N], one episode per candidate on the running graph."""

    accepts_bound = False

    def __init__(self, space, scenario='pulse', node=None, executor=None,
                 controller='/attitude_controller', plant='/plant_sim', timeout_s=300.0,
                 wait_s=30.0):
        """Attach to the graph through `node` (or a node of its own), wait for its services."""
        from .graph_session import GraphSession
        from .scenario import load_scenario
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
        self.log = AttitudeLog(node)
        self.session.wait_for_graph(wait_s)
        self.timeout_s = timeout_s
        self.episodes = 0
        self.retries = 0

    def fly(self, params):
        """
        Fly one episode with `params`; return {'t' [K] s, 'r' [K, 3], 'err' [K, 3]} (rad).

        The K = duration x rate samples are the /attitude stamps t0 + k/rate after the release
        of the plant; a sample the log did not receive raises GraphError (a lost sample would
        bias the IAE low).
        """
        from .graph_session import GraphError
        ses, log, sc = self.session, self.log, self.scenario
        ses.pause(True)
        if params:
            self._retry(lambda: ses.set_parameters(params))
        self._retry(self._reset)
        changes = sc.setpoint_changes()
        ses._publish_setpoint(0, changes[0][1])
        ses._spin_until(lambda: False, 0.05)
        log.clear()
        log.active = True
        ses.pause(False)
        if not ses._spin_until(lambda: bool(log.samples), 10.0):
            raise GraphError('no /attitude arrived after the plant was released.')
        t0 = min(log.samples)
        for t, r in changes[1:]:
            ses._publish_setpoint(t0 + round(t * 1e9), r)
        period = round(1e9 / sc.rate_hz)
        stamps = [t0 + k * period for k in range(sc.n_samples)]
        last = stamps[-1]
        done = ses._spin_until(lambda: max(log.samples) >= last, self.timeout_s)
        ses.pause(True)
        ses._spin_until(lambda: all(log.has(s) for s in stamps), 1.0)
        log.active = False
        if not done:
            raise GraphError(f'the episode did not finish within {self.timeout_s} s.')
        missing = [k for k, s in enumerate(stamps) if not log.has(s)]
        if missing:
            raise GraphError(f'{len(missing)} of {len(stamps)} samples were lost '
                             f'(first: sample {missing[0]}).')
        t = (np.array(stamps) - t0) / 1e9
        r = sc.setpoints(t)
        return {'t': t, 'r': r, 'err': log.error(stamps, r)}

    def _reset(self):
        """
        Reset the plant, let its fresh sample pass the controller, then reset the controller.

        In lockstep the plant publishes a sample on reset; a controller reset first would step
        its law on that sample before the episode (a duplicate first step).
        """
        from std_srvs.srv import Trigger
        from .graph_session import GraphError
        ses = self.session
        for client in (ses._reset_plant, ses._reset_ctrl):
            response = ses._call(client, Trigger.Request(), 'reset')
            if not response.success:
                raise GraphError(f'{client.srv_name} refused: {response.message}')
            ses._spin_until(lambda: False, 0.1)

    def _retry(self, call, attempts=6):
        """Call `call()`, retrying when a service did not answer in time (a busy node)."""
        from .graph_session import GraphError
        for attempt in range(attempts):
            try:
                return call()
            except GraphError as exc:
                if 'did not answer' not in str(exc) or attempt == attempts - 1:
                    raise

    def params_cost(self, params, attempts=3):
        """Fly one full controller parameter dict; return its J [deg s] (retry lost samples)."""
        from .graph_session import GraphError
        for attempt in range(attempts):
            try:
                run = self.fly(params)
                break
            except GraphError as exc:
                if 'lost' not in str(exc) or attempt == attempts - 1:
                    raise
                self.retries += 1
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
