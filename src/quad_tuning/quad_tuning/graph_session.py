"""
Fly one scenario episode through the running graph, as a user's stand would be flown.

Only standard interfaces: the candidate's parameters go to `/attitude_controller` through the
rcl_interfaces SetParameters service, `~/reset` (std_srvs/Trigger) clears controller and plant,
`/plant_sim/pause` (std_srvs/SetBool) holds the simulation between episodes, the scenario's
setpoint schedule is published on /attitude_setpoint (stamped: each breakpoint takes effect at
episode start + t), and the episode is read back from /attitude, /esc_command and
/controller/state. The same code flies the lockstep simulator and the real stand (no pause
service there: the episode starts at the next sample).
"""
import math
import re
import time

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool, Trigger

from quad_attitude_control import interface as itf, wire
from quad_logging.bag import BagBuffer, TYPESTORE, bag_qos, exact_cdr


RECORD_QUEUE_DEPTH = 20000
# Wall time a lockstep episode waits for the samples the middleware repairs: in all, and with
# no sample arriving (nothing more is coming).
REPAIR_WAIT_S = 60.0
REPAIR_STALL_S = 5.0
MIN_ANSWERED = 0.99      # an episode with fewer of its samples answered is flown again
NEXT_STAMP = re.compile(r'next sample stamp (\d+) ns')


class GraphError(RuntimeError):
    """A graph step failed (service missing, parameter rejected, no data): one sentence."""


class IncompleteEpisode(GraphError):
    """The episode flew, but the recorder did not receive every /attitude sample."""


def to_parameter(name, value):
    """Return an rcl_interfaces/Parameter for a Python bool, int, float, str or list of floats."""
    pv = ParameterValue()
    if isinstance(value, bool):
        pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, str):
        pv.type, pv.string_value = ParameterType.PARAMETER_STRING, value
    elif isinstance(value, (list, tuple, np.ndarray)):
        pv.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        pv.double_array_value = [float(v) for v in value]
    else:
        raise TypeError(f'parameter {name}: unsupported value {value!r}')
    return Parameter(name=name, value=pv)


def _unchanged_for(read, seconds):
    """Return a check that is True once read() has kept its value for `seconds` of wall time."""
    last = [read(), time.monotonic()]

    def check():
        value = read()
        if value != last[0]:
            last[:] = [value, time.monotonic()]
            return False
        return time.monotonic() - last[1] > seconds
    return check


class GraphSession:
    """Drive episodes on a running graph from one rclpy node (spun by this class)."""

    def __init__(self, node, executor, controller='attitude_controller', plant='plant_sim',
                 max_missing_fraction=0.0):
        # Names relative to `node`'s namespace: a probe node in /stand2 drives /stand2's graph.
        # max_missing_fraction: 0 for a lockstep simulator (every sample must arrive); a
        # real-time stand may lose a frame now and then (its metrics use what arrived).
        self.max_missing_fraction = max_missing_fraction
        self._has_pause = None
        self.node = node
        self.executor = executor
        self.controller = controller
        self.plant = plant
        # transient local as setpoint_player (interface.SETPOINT_DURABILITY): a late recorder
        # gets the schedule; the controller's volatile reader matches it.
        reliable = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy[itf.SETPOINT_DURABILITY.upper()],
                              history=HistoryPolicy.KEEP_LAST, depth=itf.SETPOINT_QOS_DEPTH)
        self.setpoint_pub = node.create_publisher(Vector3Stamped, itf.SETPOINT_TOPIC, reliable)
        self._recording = None
        self._last_stamp_ns = None
        self._max_seen_ns = -1
        self._floor_ns = -1
        self._attitude_sub = None
        self._attitude_reliable = None
        # Raw (CDR) callbacks: the recorder only notes the stamp and keeps the bytes, so it
        # keeps pace with lockstep; decoding happens once the episode is over.
        self._esc_sub = self._state_sub = None
        self._subscribe_commands()
        self._set_params = node.create_client(SetParameters, f'{controller}/set_parameters')
        self._get_params = node.create_client(GetParameters, f'{controller}/get_parameters')
        self._reset_ctrl = node.create_client(Trigger, f'{controller}/reset')
        self._reset_plant = node.create_client(Trigger, f'{plant}/reset')
        self._set_plant_params = node.create_client(SetParameters, f'{plant}/set_parameters')
        self._pause = node.create_client(SetBool, f'{plant}/pause')

    def _subscribe_commands(self):
        """
        (Re)create the readers of /esc_command and /controller/state.

        Deep reader queues: lockstep runs as fast as plant and controller exchange messages, and
        a recorder that falls behind must buffer, not drop (best effort keeps `depth`).
        """
        for sub in (self._esc_sub, self._state_sub):
            if sub is not None:
                self.node.destroy_subscription(sub)
        deep = RECORD_QUEUE_DEPTH
        self._esc_sub = self.node.create_subscription(JointState, itf.ESC_TOPIC, self._on_esc,
                                                      deep, raw=True)
        self._state_sub = self.node.create_subscription(JointState, itf.STATE_TOPIC,
                                                        self._on_state, deep, raw=True)

    # -- plumbing ---------------------------------------------------------------------------
    def _spin_until(self, predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.005)
        return True

    def _call(self, client, request, what, timeout_s=10.0, attempt_s=3.0):
        """
        Call a service and return its response, asking again every `attempt_s`.

        Fast DDS can match a new client's request writer before the server has matched the
        response reader, and then the first response is lost; every call made here is
        idempotent (set parameters, reset, pause), so asking again is safe.
        """
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise GraphError(f'{client.srv_name} is not available: is the graph running?')
        deadline = time.monotonic() + timeout_s
        while True:
            future = client.call_async(request)
            wait = min(attempt_s, max(0.0, deadline - time.monotonic()))
            if self._spin_until(future.done, wait):
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise GraphError(f'{what} ({client.srv_name}) did not answer in {timeout_s} s.')

    def wait_for_graph(self, timeout_s=20.0):
        """
        Wait for the controller's and the plant's services, then for the recorder's topics.

        A service seen is not a topic matched: on a loaded machine the recorder's readers can
        match the controller's writers seconds after its services appear, and an episode
        flown before that records no /esc_command (the bag then lacks it). So the wait ends
        when /attitude, /esc_command and /controller/state each have a matched publisher.
        """
        for client in (self._set_params, self._reset_ctrl, self._reset_plant):
            if not client.wait_for_service(timeout_sec=timeout_s):
                raise GraphError(f'{client.srv_name} did not appear within {timeout_s} s.')
        if self._attitude_sub is None:
            self._subscribe_attitude(timeout_s)
        subs = (self._attitude_sub, self._esc_sub, self._state_sub)
        if not self._spin_until(lambda: all(s.get_publisher_count() for s in subs), timeout_s):
            unmatched = [s.topic_name for s in subs if not s.get_publisher_count()]
            raise GraphError(f'no publisher matched {", ".join(unmatched)} within '
                             f'{timeout_s} s.')

    def _subscribe_attitude(self, timeout_s):
        # Ask for reliable delivery where every publisher offers it (plant_sim in lockstep),
        # else the sensor-data best effort that any /attitude publisher serves.
        found = self._spin_until(
            lambda: self.node.get_publishers_info_by_topic(itf.ATTITUDE_TOPIC), timeout_s)
        if not found:
            raise GraphError(f'nobody publishes {itf.ATTITUDE_TOPIC}.')
        infos = self.node.get_publishers_info_by_topic(itf.ATTITUDE_TOPIC)
        reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE if reliable
                         else qos_profile_sensor_data.reliability,
                         history=HistoryPolicy.KEEP_LAST, depth=RECORD_QUEUE_DEPTH)
        self._attitude_reliable = reliable
        self._attitude_sub = self.node.create_subscription(
            Imu, itf.ATTITUDE_TOPIC, self._on_attitude, qos, raw=True)

    def set_parameters(self, params):
        """Set a whole parameter set on the controller; raise GraphError with its reasons."""
        request = SetParameters.Request(
            parameters=[to_parameter(k, v) for k, v in params.items()])
        # The first bulk set of a fresh controller builds its law (numba): allow for it.
        result = self._call(self._set_params, request, 'setting parameters', timeout_s=60.0,
                            attempt_s=10.0)
        failed = [f'{p.name}: {r.reason}' for p, r in zip(request.parameters, result.results)
                  if not r.successful]
        if failed:
            raise GraphError('the controller rejected ' + '; '.join(failed))

    def get_parameters(self, names):
        """Return {name: value} of the controller's parameters `names` (bool, int, float, str)."""
        result = self._call(self._get_params, GetParameters.Request(names=list(names)),
                            'reading parameters')
        fields = {ParameterType.PARAMETER_BOOL: 'bool_value',
                  ParameterType.PARAMETER_INTEGER: 'integer_value',
                  ParameterType.PARAMETER_DOUBLE: 'double_value',
                  ParameterType.PARAMETER_STRING: 'string_value',
                  ParameterType.PARAMETER_DOUBLE_ARRAY: 'double_array_value'}
        return {n: getattr(v, fields[v.type]) if v.type in fields else None
                for n, v in zip(names, result.values)}

    def end_episode_at(self, stamp_ns):
        """Make the lockstep plant pause by itself before its sample stamped `stamp_ns`."""
        request = SetParameters.Request(
            parameters=[to_parameter('lockstep_pause_at_ns', int(stamp_ns))])
        result = self._call(self._set_plant_params, request, 'setting the episode end')
        if not result.results[0].successful:
            raise GraphError(f'{self.plant} refused lockstep_pause_at_ns: '
                             f'{result.results[0].reason}')

    def reset(self):
        """
        Reset controller and plant (integrators, fractional memories, adaptive gains, state).

        Returns the stamp [ns] of the plant's next /attitude sample when the plant announces it
        (plant_sim in lockstep: "... next sample stamp <ns> ns" in the Trigger response), else
        None (plant_sim in real time, the serial bridge).
        """
        start = None
        for client in (self._reset_ctrl, self._reset_plant):
            response = self._call(client, Trigger.Request(), 'reset')
            if not response.success:
                raise GraphError(f'{client.srv_name} refused: {response.message}')
            if client is self._reset_plant:
                found = NEXT_STAMP.search(response.message or '')
                start = int(found.group(1)) if found else None
        return start

    def pause(self, paused):
        """Hold or release the simulation (no-op on a stand, which has no pause service)."""
        if self._has_pause is None:
            self._has_pause = self._pause.wait_for_service(timeout_sec=1.0)
        if self._has_pause:
            self._call(self._pause, SetBool.Request(data=paused), 'pause')

    # -- recording -------------------------------------------------------------------------
    def _on_attitude(self, data):
        stamp = wire.stamp_ns(data)
        self._max_seen_ns = max(self._max_seen_ns, stamp)
        if stamp <= self._floor_ns:        # in flight before the episode (paused and reset)
            return
        self._last_stamp_ns = stamp
        if self._recording is not None:
            self._recording['attitude'][stamp] = data

    def _on_esc(self, data):
        stamp = wire.stamp_ns(data)
        if self._recording is not None and stamp > self._floor_ns:
            self._recording['esc'][stamp] = data

    def _on_state(self, data):
        stamp = wire.stamp_ns(data)
        if self._recording is not None and stamp > self._floor_ns:
            self._recording['signals'][stamp] = data

    @staticmethod
    def _decode(rec):
        """Turn the raw records into values and fill the bag (once, after the episode)."""
        bag = rec['bag']
        ns = rec.get('namespace', '/')
        for topic, msgtype, key in ((itf.absolute(itf.ATTITUDE_TOPIC, ns), itf.ATTITUDE_TYPE,
                                     'attitude'),
                                    (itf.absolute(itf.ESC_TOPIC, ns), itf.ESC_TYPE, 'esc'),
                                    (itf.absolute(itf.STATE_TOPIC, ns), itf.STATE_TYPE,
                                     'signals')):
            decoded = {}
            for stamp, data in rec[key].items():
                data = exact_cdr(msgtype, data)
                bag.records.append((topic, msgtype, stamp, data))
                msg = TYPESTORE.deserialize_cdr(data, msgtype)
                if key == 'attitude':
                    q, w = msg.orientation, msg.angular_velocity
                    decoded[stamp] = (itf.quaternion_to_euler(q.x, q.y, q.z, q.w),
                                      (w.x, w.y, w.z))
                elif key == 'esc':
                    decoded[stamp] = tuple(msg.effort)
                else:
                    decoded[stamp] = dict(zip(msg.name, msg.position))
            rec[key] = decoded
        rec['esc_filled'] = GraphSession._fill_esc(rec, bag, itf.absolute(itf.ESC_TOPIC, ns))
        return rec

    @staticmethod
    def _fill_esc(rec, bag, topic):
        """
        Put the /esc_command samples the recorder lost into the bag; return how many.

        /esc_command is reliable with keep last 1 (a command, not a log): a sample the recorder's
        reader loses under load cannot be repaired, and on a busy machine it lost most or all of
        an episode's. /controller/state (keep last 20000, repaired) carries the same sample's
        command as esc1..esc4, so the missing message is rebuilt from it: the same stamp,
        names, frame and pulse widths as the controller published.
        """
        filled = 0
        for stamp, sig in rec['signals'].items():
            if stamp in rec['esc'] or not all(n in sig for n in itf.ESC_NAMES):
                continue
            effort = tuple(float(sig[n]) for n in itf.ESC_NAMES)
            msg = JointState(name=list(itf.ESC_NAMES), effort=list(effort))
            msg.header.frame_id = itf.FRAME_ID
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp), 1_000_000_000)
            bag.records.append((topic, itf.ESC_TYPE, stamp,
                                exact_cdr(itf.ESC_TYPE, serialize_message(msg))))
            rec['esc'][stamp] = effort
            filled += 1
        return filled

    def _publish_setpoint(self, stamp_ns, r):
        msg = Vector3Stamped()
        msg.header.frame_id = itf.FRAME_ID
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        msg.vector.x, msg.vector.y, msg.vector.z = (float(v) for v in r)
        self.setpoint_pub.publish(msg)
        if self._recording is not None:
            self._recording['bag'].add(itf.absolute(itf.SETPOINT_TOPIC,
                                                    self.node.get_namespace()),
                                       itf.SETPOINT_TYPE, stamp_ns,
                                       serialize_message(msg))

    # -- the episode -----------------------------------------------------------------------
    def run_episode(self, scenario, params=None, timeout_s=120.0, progress=None, stall_s=10.0,
                    attempts=3, on_retry=None):
        """
        Fly `scenario` (optionally with `params` first); return the recorded episode.

        Returns a dict: t [K] s from the episode start, r [K,3] rad (the setpoint in effect at
        each sample), y [K,3] rad and rates [K,3] rad/s (as published on /attitude),
        esc [K,4] us, signals {name: [K]}, bag (a BagBuffer of every message).
        An episode the recorder saw incomplete (Fast DDS now and then loses one reliable
        /attitude sample to it; the plant and controller, which wait for each other, lose none)
        or that stalled (no new /attitude for `stall_s` of wall time) is flown again, up to
        `attempts` times in all (`on_retry(exc)` is told each time); lockstep is
        deterministic, so a re-flown episode is the same episode.
        """
        for attempt in range(1, attempts + 1):
            try:
                return self._fly_once(scenario, params, timeout_s, progress, stall_s)
            except IncompleteEpisode as exc:
                if attempt == attempts:
                    raise
                if on_retry:
                    on_retry(exc)

    def _fly_once(self, scenario, params, timeout_s, progress, stall_s):
        self.pause(True)
        if params:
            self.set_parameters(params)
        start = self.reset()
        self._spin_until(lambda: False, 0.1)           # samples still in flight arrive now
        self._floor_ns = self._max_seen_ns             # ... and everything up to them is stale
        if start is not None:                          # (a backlog may still be queued)
            self._floor_ns = max(self._floor_ns, start - 1)
        changes = scenario.setpoint_changes()
        if len(changes) > itf.SETPOINT_QOS_DEPTH:
            raise GraphError(f'the scenario has {len(changes)} setpoint changes; '
                             f'/attitude_setpoint keeps the last {itf.SETPOINT_QOS_DEPTH} '
                             '(split the scenario).')
        self._recording = {'bag': BagBuffer(), 'attitude': {}, 'esc': {}, 'signals': {},
                           'namespace': self.node.get_namespace()}
        self._publish_setpoint(0, changes[0][1])      # zero stamp: in effect now
        if start is not None:
            # Lockstep: the whole schedule is with the controller before the plant moves, so
            # the episode does not depend on how fast this process is (a setpoint published
            # after its stamp would take effect late, by as much as this process lags).
            for t, r in changes[1:]:
                self._publish_setpoint(start + round(t * 1e9), r)
            # ... and it pauses by itself after the last sample: no run-on past the episode
            # for this process to drain before the next one.
            self.end_episode_at(start + scenario.n_samples * round(1e9 / scenario.rate_hz))
        self._spin_until(lambda: False, 0.05)          # let the reliable setpoints arrive
        if start is not None and not self.setpoint_pub.wait_for_all_acked(Duration(seconds=5)):
            raise GraphError('the controller did not acknowledge the setpoint schedule within '
                             '5 s.')
        self._last_stamp_ns = None
        self.pause(False)
        if not self._wait_first_sample(timeout_s, stall_s=10.0):
            raise GraphError('no /attitude arrived after the plant was released.')
        # Lockstep: the episode starts at the announced stamp (a sample repaired late by the
        # middleware may arrive after later ones).
        t0 = start if start is not None else min(self._recording['attitude'])
        if start is None:
            for t, r in changes[1:]:
                self._publish_setpoint(t0 + round(t * 1e9), r)
        period_ns = round(1e9 / scenario.rate_hz)
        end_ns = t0 + (scenario.n_samples - 1) * period_ns     # the last sample's stamp
        last_report = [0.0]

        stalled = _unchanged_for(lambda: self._last_stamp_ns, stall_s)

        def done():
            if stalled():
                return True
            if progress and self._last_stamp_ns is not None:
                now = (self._last_stamp_ns - t0) / 1e9
                if now - last_report[0] >= 1.0:
                    last_report[0] = now
                    progress(now)
            return self._last_stamp_ns is not None and self._last_stamp_ns >= end_ns

        finished = self._spin_until(done, timeout_s)
        if not finished or self._last_stamp_ns < end_ns:
            self.pause(True)
            self._recording = None
            at = (self._last_stamp_ns - t0) / 1e9
            if finished:
                raise IncompleteEpisode(f'no /attitude for {stall_s:.0f} s of wall time at '
                                        f't = {at:.2f} s of the episode (stalled graph).')
            raise GraphError(f'the episode did not finish within {timeout_s} s of wall time.')
        self.pause(True)
        # A reliable sample dropped on the way (a full queue or socket buffer) is repaired after
        # the writer's next heartbeat: wait for the episode to be complete, the controller's
        # answers included (the CI machine's recorder once lost 81 % of /controller/state in a
        # burst and the bag went out 0.05 s later). /controller/state is repairable (keep last
        # RECORD_QUEUE_DEPTH), /esc_command (keep last 1) is not, so the state is waited for.
        rec = self._recording

        def in_episode(stamps):
            return sum(t0 <= s <= end_ns for s in stamps)

        def complete():
            return (in_episode(rec['attitude']) >= scenario.n_samples
                    and in_episode(rec['signals'].keys() | rec['esc'].keys())
                    >= scenario.n_samples)

        if self.max_missing_fraction:
            self._spin_until(complete, 0.2)
        else:
            # Repairs come in rounds (a starved recorder: 6-16 s here): wait while they make
            # progress, up to REPAIR_WAIT_S in all.
            stuck = _unchanged_for(lambda: (len(rec['attitude']), len(rec['signals'])),
                                   REPAIR_STALL_S)
            self._spin_until(lambda: complete() or stuck(), REPAIR_WAIT_S)
        self._spin_until(lambda: False, 0.05)          # the last commands and states
        rec, self._recording = self._recording, None
        if not rec['esc'] and not rec['signals']:
            # Matched, yet nothing of the controller's arrived (seen on loaded CI machines,
            # then for every later episode of the same readers): new readers, and fly again.
            self._subscribe_commands()
            self._spin_until(lambda: self._esc_sub.get_publisher_count()
                             and self._state_sub.get_publisher_count(), 10.0)
            raise IncompleteEpisode('the recorder received nothing from the controller '
                                    '(/esc_command, /controller/state) in the episode.')
        answered = in_episode(rec['signals'].keys() | rec['esc'].keys())
        if not self.max_missing_fraction and answered < MIN_ANSWERED * scenario.n_samples:
            # Repairs stopped with most answers missing: the controller's writers had not yet
            # matched these readers when the episode began (volatile: what was published before
            # is never sent; clean clone cc26 beside another test run, load 5-7: 80 of 3000
            # answered, and the bag went out). The readers are matched now: fly again.
            raise IncompleteEpisode(
                f'the recorder received the controller\'s answer to {answered} of '
                f'{scenario.n_samples} samples (repairs stopped).')
        rec = self._decode(rec)
        self._finish_bag(rec['bag'], t0)
        return self._assemble(rec, scenario, t0, end_ns)

    def _finish_bag(self, bag, t0):
        """Start the episode's bag at its first sample; note each topic's offered QoS."""
        bag.start_at(t0)
        ns = self.node.get_namespace()
        for topic in (itf.ATTITUDE_TOPIC, itf.SETPOINT_TOPIC, itf.ESC_TOPIC, itf.STATE_TOPIC):
            name = itf.absolute(topic, ns)          # the bag's records carry resolved names
            bag.qos[name] = [bag_qos(info.qos_profile)
                             for info in self.node.get_publishers_info_by_topic(name)]

    def _wait_first_sample(self, timeout_s, stall_s):
        """
        Wait for the episode's first /attitude sample; return False if none came.

        Samples from before the reset may still be queued (the lockstep plant runs ahead of
        this process until the pause reaches it, up to minutes of simulated time on a loaded
        machine): they are dropped by stamp, and the wait goes on while they drain, until
        `stall_s` passes with no /attitude at all or `timeout_s` in all.
        """
        stalled = _unchanged_for(lambda: self._max_seen_ns, stall_s)
        return (self._spin_until(lambda: stalled() or self._last_stamp_ns is not None,
                                 timeout_s)
                and self._last_stamp_ns is not None)

    def _assemble(self, rec, scenario, t0, end_ns):
        stamps = sorted(s for s in rec['attitude'] if t0 <= s <= end_ns)
        missing = scenario.n_samples - len(stamps)
        if missing > self.max_missing_fraction * scenario.n_samples:
            period = round(1e9 / scenario.rate_hz)
            have = {round((s - t0) / period) for s in stamps}
            gaps = sorted(set(range(scenario.n_samples)) - have)[:5]
            raise IncompleteEpisode(
                f'{missing} of {scenario.n_samples} /attitude samples were not received '
                f'(samples {gaps} of the episode, counted from its first); the metrics would '
                'be wrong.')
        t = (np.array(stamps, dtype=np.int64) - t0) / 1e9
        y = np.array([rec['attitude'][s][0] for s in stamps])
        rates = np.array([rec['attitude'][s][1] for s in stamps])
        nan4 = (math.nan,) * 4
        names = sorted({n for sig in rec['signals'].values() for n in sig})
        signals = {n: np.array([rec['signals'].get(s, {}).get(n, math.nan) for s in stamps])
                   for n in names}
        # Commands the recorder lost are already rebuilt from /controller/state (_fill_esc).
        esc = np.array([rec['esc'].get(s, nan4) for s in stamps])
        return {'t': t, 'r': scenario.setpoints(t), 'y': y, 'rates': rates, 'esc': esc,
                'signals': signals, 'bag': rec['bag'], 't0_ns': t0}
