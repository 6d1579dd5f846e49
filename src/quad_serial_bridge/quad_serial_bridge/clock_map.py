"""
The host time at which the board took a telemetry sample, from the board's own clock.

The receipt time is not it: frames that wait in a buffer arrive together (a USB serial chip's
latency timer, a bridge thread that woke late), and every frame of such a batch would get the
batch's receipt time. On this 2-core machine under load that put two samples of a realtime
flight on one 20 ms slot and left the next empty in 286 of 3244 samples (issue 26: identify
refused 8.8 % "missing" samples while the bag had lost one). The board's t_us is on its sample
grid, so the stamp is board time + offset, where the offset is the smallest (receipt - wire
time - board time) over the last WINDOW_S of board time: a frame cannot arrive before it was
sent, and the fastest deliveries tell the clocks' offset. A late batch shorter than the window
moves no stamp; a board clock that runs slow (an Uno's ceramic resonator is within 0.5 %) makes
the stamps early by at most drift x WINDOW_S (5 ms), one that runs fast moves the offset at
once. A stamp is never later than its frame's receipt. Observe every frame of a batch before
stamping any (`observe`, then `stamp_ns`): the newest frame of a batch tells the offset best.
"""
from collections import deque

WINDOW_S = 1.0
"""The board time [s] over which the fastest delivery sets the offset."""


class ClockMap:
    """Map the board's unwrapped time [ns] to host time [ns] (see the module docstring)."""

    def __init__(self, window_s=WINDOW_S):
        """Start with no offset (the first frame sets it)."""
        self.window_ns = int(window_s * 1e9)
        self._mins = deque()        # (board ns, offset sample ns), samples increasing
        self._last_board_ns = None

    def observe(self, board_ns, receipt_ns, wire_ns=0):
        """Take a frame sampled at board time `board_ns` and received at host `receipt_ns`."""
        if self._last_board_ns is not None and board_ns < self._last_board_ns:
            self._mins.clear()      # the board restarted its clock
        self._last_board_ns = board_ns
        sample = receipt_ns - wire_ns - board_ns
        while self._mins and self._mins[-1][1] >= sample:
            self._mins.pop()
        self._mins.append((board_ns, sample))
        while self._mins[0][0] < board_ns - self.window_ns:
            self._mins.popleft()

    @property
    def offset_ns(self):
        """Return host time - board time [ns] now (None before the first frame)."""
        return self._mins[0][1] if self._mins else None

    def stamp_ns(self, board_ns):
        """Return the host time [ns] of a sample taken at board time `board_ns` [ns]."""
        return board_ns + self._mins[0][1]
