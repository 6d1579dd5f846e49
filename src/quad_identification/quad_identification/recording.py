"""
One recorded flight as arrays: read from any MCAP (or sqlite3) rosbag2 with the graph's topics.

Needs /attitude (sensor_msgs/Imu) and /esc_command (sensor_msgs/JointState, effort = pulse widths
[us] named esc1..esc4, stamped with the /attitude sample they answer) and /attitude_setpoint
(geometry_msgs/Vector3Stamped, in effect for at least half of the samples: it finds the hold
and the excitation); /controller/state (esc1..esc4 in position) fills commands the recorder
missed. Samples are aligned by header stamp, so the order and timing of the bag's records do
not matter.

The link: a command reaches a stand through serial_bridge in whole microseconds (the serial
protocol's uint16 pulse widths, rounded half to even as protocol.py does), through plant_sim as
published. A bag holding serial_bridge's /esc_applied is a serial flight (`link='auto'`); the
commands are then rounded as the link did (a realtime flight fitted with the unrounded ones
passed the noise check at 1.97x with the truth up to 23 CIs away; rounded: 0.98x, within).

The board's armed flag (/esc_applied's `armed`): the motors ran the commands only while it was
set. Samples before the board was armed and after it was disarmed at the end of the recording
are left out; a board disarmed before the hold was flown (the bridge's 100 ms telemetry
fail-safe on a busy machine, a kill) or disarmed and armed again is refused. (CI, 2026-12-21:
a realtime flight disarmed at 48 s, the hold flown with the motors stopped, was fitted with the
controller's commands: residual 0.45 rad on the hold, so the noise check passed, and exit 0 with
the truth 2-118 CIs away.)
"""
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from quad_attitude_control import interface as itf


class RecordingError(ValueError):
    """A bag that cannot be identified from (the message says why and what to do)."""


@dataclass
class Recording:
    """A flight sampled at rate_hz: t [K] s from the first sample, angles in rad."""

    t: np.ndarray             # [K] s
    att: np.ndarray           # [K, 3] roll, pitch, yaw as published [rad]
    rates: np.ndarray         # [K, 3] p, q, r [rad/s]
    esc: np.ndarray           # [K, 4] command applied after sample k [us]
    setpoint: np.ndarray      # [K, 3] setpoint in effect at sample k [rad] (NaN: unknown)
    rate_hz: float
    segments: list            # [(first, end)] sample ranges without a gap
    filled_esc: int = 0       # commands taken from /controller/state or held over a gap
    source: str = ''
    link: str = 'graph'       # how the commands reached the stand: 'serial' (whole us), 'graph'
    t0_ns: int = 0            # stamp of the first sample [ns]
    from_board: int = 0       # commands taken from the board's pulses (/esc_applied)
    disarmed_cut: tuple = (0, 0)   # samples left out before the board armed, after it disarmed

    @property
    def n(self):
        """Return K, the number of samples."""
        return len(self.t)


def _stamp(msg):
    return itf.stamp_to_ns(msg.header.stamp)


def _contract_name(topic, wanted):
    """Return the contract's (relative) name of a recorded topic name, or None."""
    for name in wanted:
        if topic == name or topic == itf.absolute(name) or topic.endswith('/' + name):
            return name
    return None


LINKS = ('auto', 'serial', 'graph')
ARMED = itf.ESC_APPLIED_NAMES[4]          # the board's armed flag in /esc_applied


def read_recording(path, max_missing=0.05, link='auto'):
    """
    Return the Recording of a rosbag2 folder; RecordingError for a bag that cannot serve.

    link: 'serial' (commands rounded to whole us), 'graph' (as recorded), or 'auto' (serial
    when the bag holds /esc_applied).
    """
    if link not in LINKS:
        raise ValueError(f"link must be one of {', '.join(LINKS)}, got {link!r}.")
    from rosbags.rosbag2 import Reader
    from quad_logging.bag import TYPESTORE
    path = Path(path)
    if not path.exists():
        raise RecordingError(f'{path} does not exist; give the folder `ros2 bag record` wrote.')
    wanted = {itf.ATTITUDE_TOPIC, itf.ESC_TOPIC, itf.SETPOINT_TOPIC, itf.STATE_TOPIC,
              itf.ESC_APPLIED_TOPIC}
    topics = {name: [] for name in wanted}
    try:
        with Reader(path) as reader:
            # bags hold resolved names (/attitude, or /stand2/attitude under a namespace)
            names = {c.topic: _contract_name(c.topic, wanted) for c in reader.connections}
            conns = [c for c in reader.connections if names[c.topic]]
            serial = any(names[c.topic] == itf.ESC_APPLIED_TOPIC for c in conns)
            for conn, _, data in reader.messages(connections=conns):
                topics[names[conn.topic]].append(
                    TYPESTORE.deserialize_cdr(data, conn.msgtype))
    except RecordingError:
        raise
    except Exception as exc:         # rosbags raises its own types for a broken bag
        raise RecordingError(f'{path} is not a readable rosbag2 ({exc}).') from exc
    for topic in (itf.ATTITUDE_TOPIC, itf.ESC_TOPIC):
        if not topics[topic]:
            a, e, sp = (itf.absolute(t) for t in (itf.ATTITUDE_TOPIC, itf.ESC_TOPIC,
                                                  itf.SETPOINT_TOPIC))
            raise RecordingError(f'{path} has no {itf.absolute(topic)} messages; record {a} '
                                 f'and {e} (and {sp}).')
    rec = _assemble(topics, str(path), max_missing)
    armed, pulses = _applied(topics[itf.ESC_APPLIED_TOPIC], rec)
    rec.link = ('serial' if serial else 'graph') if link == 'auto' else link
    if rec.link == 'serial':
        rec.esc = np.round(rec.esc)           # half to even, as protocol.py's round()
        rec.from_board = _board_commands(rec.esc, pulses, armed)
    return armed_span(rec, armed)


def _attitude(msgs):
    by_stamp = {}
    for m in msgs:
        q, w = m.orientation, m.angular_velocity
        by_stamp[_stamp(m)] = (itf.quaternion_to_euler(q.x, q.y, q.z, q.w), (w.x, w.y, w.z))
    return by_stamp


def _commands(esc_msgs, state_msgs):
    def pick(names, values):
        index = {n: i for i, n in enumerate(names)}
        if not all(n in index for n in itf.ESC_NAMES):
            return None
        return tuple(float(values[index[n]]) for n in itf.ESC_NAMES)
    from_state = {}
    for m in state_msgs:
        cmd = pick(list(m.name), m.position)
        if cmd is not None:
            from_state[_stamp(m)] = cmd
    esc = {}
    for m in esc_msgs:
        names = list(m.name) or list(itf.ESC_NAMES)
        cmd = pick(names, m.effort) if len(m.effort) >= 4 else None
        if cmd is not None:
            esc[_stamp(m)] = cmd
    return esc, from_state


def _assemble(topics, source, max_missing):
    att = _attitude(topics[itf.ATTITUDE_TOPIC])
    stamps = np.array(sorted(att), dtype=np.int64)
    if len(stamps) < 100:
        raise RecordingError(f'{source} has only {len(stamps)} /attitude samples; record the '
                             'whole identification flight (config/scenarios/identify.yaml).')
    period = int(np.median(np.diff(stamps)))
    index = np.round((stamps - stamps[0]) / period).astype(np.int64)
    K = int(index[-1]) + 1
    have = np.zeros(K, bool)
    have[index] = True
    if 1.0 - have.mean() > max_missing:
        raise RecordingError(f'{source}: {K - have.sum()} of {K} /attitude samples are missing '
                             f'(more than {max_missing:.0%}); record again.')
    y = np.full((K, 3), np.nan)
    w = np.full((K, 3), np.nan)
    for s, k in zip(stamps, index):
        y[k], w[k] = att[s]
    esc, from_state = _commands(topics[itf.ESC_TOPIC], topics[itf.STATE_TOPIC])
    cmd = np.full((K, 4), np.nan)
    filled = 0
    for s, k in zip(stamps, index):
        if s in esc:
            cmd[k] = esc[s]
        elif s in from_state:
            cmd[k] = from_state[s]
            filled += 1
    lacking = int(np.isnan(cmd[have, 0]).sum())
    if lacking > max_missing * have.sum():
        raise RecordingError(f'{source}: {lacking} of {int(have.sum())} /attitude samples '
                             f'({lacking / have.sum():.1%}, more than {max_missing:.0%}) have no '
                             '/esc_command (nor /controller/state) with their stamp; the '
                             'commands must carry the stamp of the sample they answer (the '
                             'controller does this) and the recorder must keep them.')
    filled += _hold_missing(cmd)
    setpoint = _setpoints(topics[itf.SETPOINT_TOPIC], stamps[0], period, K)
    _check_setpoints(setpoint, have, source)
    return Recording(t=np.arange(K) * period / 1e9, att=y, rates=w, esc=cmd,
                     setpoint=setpoint, rate_hz=1e9 / period, segments=_segments(have),
                     filled_esc=filled, source=source, t0_ns=int(stamps[0]))


def _applied(applied_msgs, rec):
    """
    Return /esc_applied at each sample: the armed flag [K] bool, the pulses [K, 4] [us].

    The board's pulses in force at the sample (NaN where not recorded); the armed flag of a
    sample the recorder missed as the one before (before the first: the first), True where
    nothing says (a batch flight's /esc_applied has pulses only).
    """
    period = round(1e9 / rec.rate_hz)
    armed = np.ones(rec.n, bool)
    known = np.zeros(rec.n, bool)
    pulses = np.full((rec.n, 4), np.nan)
    for m in applied_msgs:
        k = int(round((_stamp(m) - rec.t0_ns) / period))
        if not 0 <= k < rec.n:
            continue
        names = list(m.name) or list(itf.ESC_APPLIED_NAMES)
        if all(n in names for n in itf.ESC_NAMES):
            pulses[k] = [m.effort[names.index(n)] for n in itf.ESC_NAMES]
        if ARMED in names:
            armed[k] = m.effort[names.index(ARMED)] > 0.5
            known[k] = True
    if known.any():            # before the first frame recorded: as that one
        armed[:np.argmax(known)] = armed[np.argmax(known)]
    for k in range(1, rec.n):
        if not known[k] and known[k - 1]:
            armed[k], known[k] = armed[k - 1], True
    return armed, pulses


def _board_commands(esc, pulses, armed):
    """
    Take the board's pulses where they say the motors ran another command; return how many.

    The pulses in force at sample k + 1 are the command answering sample k (or, when it came
    after that tick, the one before it). Anything else - the controller's watchdog stop
    (stamped zero: it answers no sample, so it is not in the recording), a command the
    recorder lost - is what the motors ran over that period: it replaces esc[k].
    """
    taken = 0
    sent = esc.copy()
    for k in range(1, len(esc) - 1):
        board = pulses[k + 1]
        if np.isnan(board[0]) or not armed[k + 1] or np.isnan(sent[k - 1, 0]):
            continue
        if not (np.array_equal(board, sent[k]) or np.array_equal(board, sent[k - 1])):
            esc[k] = board
            taken += 1
    return taken


def armed_span(rec, armed, min_hold_s=4.0):
    """
    Return `rec` cut to the samples the board was armed for (RecordingError if it cannot serve).

    Refused: a board never armed, disarmed and armed again, or disarmed before min_hold_s of
    the hold (after its settling) were flown.
    """
    if armed.all():
        return rec
    on = np.flatnonzero(armed)
    if not len(on):
        raise RecordingError(f'{rec.source}: the board was never armed in the recording (the '
                             f'armed flag of {itf.absolute(itf.ESC_APPLIED_TOPIC)}): not armed, '
                             'or disarmed before the recording began (serial_bridge\'s log says '
                             'why); arm the stand through serial_bridge and fly again.')
    first, end = int(on[0]), int(on[-1]) + 1
    if not armed[first:end].all():
        off = first + int(np.argmin(armed[first:end]))
        back = off + int(np.argmax(armed[off:end]))
        raise RecordingError(
            f'{rec.source}: the board was disarmed at {rec.t[off]:.1f} s and armed again at '
            f'{rec.t[back]:.1f} s (the armed flag of {itf.absolute(itf.ESC_APPLIED_TOPIC)}): '
            'the motors stopped in the middle of the flight; fly it again in one go.')
    if end < rec.n:
        hold = find_hold(rec)
        flown = (end - hold[0]) / rec.rate_hz if hold else -1.0
        if flown < min_hold_s:
            when = ('with no hold in the recording' if not hold else
                    f'before the hold (from {rec.t[hold[0]]:.1f} s)' if flown <= 0 else
                    f'{flown:.1f} s into the hold (the fit needs {min_hold_s:g} s of it)')
            raise RecordingError(
                f'{rec.source}: the board was disarmed at {rec.t[end]:.1f} s of '
                f'{rec.n / rec.rate_hz:.1f} s, {when}: the motors stopped with the flight '
                'unfinished (serial_bridge disarms when the telemetry is older than 100 ms, '
                'e.g. on a busy machine; see its log). Fly again.')
    out = _slice(rec, first, end)
    out.disarmed_cut = (first, rec.n - end)
    return out


def _slice(rec, first, end):
    """Return samples [first, end) of a Recording (times from its new first sample)."""
    segments = [(max(a, first) - first, min(b, end) - first) for a, b in rec.segments
                if min(b, end) > max(a, first)]
    return replace(rec, t=rec.t[first:end] - rec.t[first], att=rec.att[first:end],
                   rates=rec.rates[first:end], esc=rec.esc[first:end],
                   setpoint=rec.setpoint[first:end], segments=segments,
                   t0_ns=rec.t0_ns + int(round(rec.t[first] * 1e9)))


def _check_setpoints(setpoint, have, source, min_share=0.5):
    """
    Refuse a flight whose setpoints are missing, or known for less than `min_share` of it.

    (Samples recorded before the first setpoint, e.g. a recorder started before the player,
    have none; they are flown in the fit as any others.)

    Without them the hold is not found, the noise is taken from the whole flight (its motion
    included) and the fit is weighted wrongly: issue 26 got ixx +3.6 %, K_tm +5.7 % with CIs
    that excluded the truth, silently.
    """
    sp = itf.absolute(itf.SETPOINT_TOPIC)
    known = int((~np.isnan(setpoint[have, 0])).sum())
    if known >= min_share * have.sum():
        return
    what = (f'has no {sp} messages' if known == 0 else
            f'has the {sp} in effect for only {known} of {int(have.sum())} samples')
    raise RecordingError(
        f'{source} {what}: the hold (the sensor noise) and the excitation cannot be found '
        f'without them. Record {sp} from the start of the flight (setpoint_player offers its '
        'schedule transient local, so a recorder started before or after it gets it) and '
        'fly again.')


def _hold_missing(cmd):
    """Hold the last command over samples without one (what the plant and the ESCs do)."""
    filled = 0
    for k in range(cmd.shape[0]):
        if np.isnan(cmd[k, 0]):
            filled += 1
            cmd[k] = cmd[k - 1] if k > 0 else np.nan
    first = np.argmax(~np.isnan(cmd[:, 0]))
    cmd[:first] = cmd[first]
    return filled


def _segments(have):
    """Return [(first, end)] runs of consecutive samples present."""
    edges = np.flatnonzero(np.diff(np.r_[0, have.astype(int), 0]))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


def _setpoints(msgs, t0_ns, period, K):
    """Return the setpoint in effect at each sample [K, 3] (NaN before the first one)."""
    out = np.full((K, 3), np.nan)
    if not msgs:
        return out
    points = sorted(((max(_stamp(m), t0_ns), (m.vector.x, m.vector.y, m.vector.z))
                     for m in msgs), key=lambda p: p[0])
    stamps = t0_ns + np.arange(K) * period
    times = np.array([p[0] for p in points])
    values = np.array([p[1] for p in points])
    idx = np.searchsorted(times, stamps, side='right') - 1
    ok = idx >= 0
    out[ok] = values[idx[ok]]
    return out


def find_hold(rec, min_s=4.0, settle_s=1.5):
    """
    Return (first, end) samples of the longest constant-setpoint stretch, after settle_s.

    None when the bag has no setpoints or no stretch of min_s + settle_s.
    """
    sp = rec.setpoint
    if np.all(np.isnan(sp)):
        return None
    change = np.r_[True, np.any(np.abs(np.diff(sp, axis=0)) > 1e-9, axis=1)
                   | np.any(np.isnan(sp[1:]), axis=1)]
    starts = np.flatnonzero(change)
    ends = np.r_[starts[1:], rec.n]
    settle = int(round(settle_s * rec.rate_hz))
    best = max(zip(starts, ends), key=lambda p: p[1] - p[0])
    if (best[1] - best[0] - settle) / rec.rate_hz < min_s or np.isnan(sp[best[0], 0]):
        return None
    return int(best[0] + settle), int(best[1])
