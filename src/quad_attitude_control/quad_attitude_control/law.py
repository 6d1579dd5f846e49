"""
The attitude control law behind one Python interface: configure, reset, step.

    law = AttitudeLaw('adaptive_it2_nl_fopid', params)   # dict, or list of N dicts
    esc_us = law.step(r, y, ydot)                        # [N, 3] rad, rad, rad/s -> [N, 4] us
    law.signals()                                        # {'roll.kp': ndarray[N], ...}
    law.set_variant('pid')                               # bumpless switch
The node is the batch of one; the tuner uses the same kernel (variants.law_step_t) directly.
The law keeps its parameters, memory and signals in the kernel's candidate-innermost layout
(PT [NP, N], MT [NM, N], sigT [NSIG, N]), so a step costs no transposes.
"""
import numpy as np

from . import params as prm
from . import variants as v
from .packing import derive_supply, new_memory, new_outputs, pack_params, variant_id


class AttitudeLaw:
    """Batch of N controllers of one variant sharing the kernel `variants.law_step_t`."""

    def __init__(self, variant='pid', params=None, rate_hz=None):
        """Create the law; params is a dict or a list of dicts (missing names = defaults)."""
        self.variant = None
        self._vid = variant_id(variant)
        self.variant = variant
        self._params = None
        self.configure(params if params is not None else {}, rate_hz=rate_hz)
        self.reset()

    @property
    def size(self):
        """Return the batch size N."""
        return self._P.shape[0]

    def configure(self, params, rate_hz=None):
        """
        Set parameters (dict or list of dicts) without clearing the memories if N is kept.

        Raises ValueError with a one-sentence reason on a bad value; nothing changes then.
        """
        rows = [params] if isinstance(params, dict) else list(params)
        full = []
        for row in rows:
            values = prm.complete(row)
            if rate_hz is not None:
                values['rate_hz'] = float(rate_hz)
            reason = prm.check_all(values)
            if reason:
                raise ValueError(reason)
            full.append(values)
        _, P = pack_params(self.variant, full)
        old = getattr(self, '_P', None)
        self._P = P
        self._PT = np.ascontiguousarray(P.T)
        self._params = full
        if old is None or old.shape != P.shape:
            self.reset()

    def set_supply_voltage(self, volts):
        """
        Fly with supply voltage `volts` [V] in the mixer from the next step; memories are kept.

        The same law as one configured with battery_v = volts (the speed limits follow it);
        params() still reports the configured battery_v, and configure() returns to it.
        """
        if not (np.isfinite(volts) and volts > 0.0):
            raise ValueError(f'supply voltage must be a positive number of volts, not {volts!r}.')
        self._P[:, v.G_VBAT] = volts
        derive_supply(self._P)
        for row in (v.G_VBAT, v.G_SMIN, v.G_SMAX):
            self._PT[row, :] = self._P[:, row]

    def supply_voltage(self, n=0):
        """Return the supply voltage [V] the mixer of candidate n uses."""
        return float(self._P[n, v.G_VBAT])

    def params(self, n=0):
        """Return the full parameter dict of candidate n."""
        return dict(self._params[n])

    def reset(self):
        """Clear integrators, fractional memories and adaptive gains."""
        self._MT = np.ascontiguousarray(new_memory(self._P).T)
        self._esc, sig = new_outputs(self.size)
        self._sigT = np.ascontiguousarray(sig.T)
        self._r, self._y, self._ydot = (np.zeros((self.size, 3)) for _ in range(3))

    def set_variant(self, name):
        """Switch variant; the next step starts the new one bumplessly (decaying offset)."""
        vid = variant_id(name)
        if vid != self._vid:
            self._vid = vid
            self.variant = name
            self._MT[v.M_SWITCH, :] = 1.0

    def step(self, r, y, ydot):
        """Advance one sample; r, y [rad], ydot [rad/s] of shape [N, 3] or [3]; return esc [us]."""
        self._r[...] = r
        self._y[...] = y
        self._ydot[...] = ydot
        v.law_step_t(self._vid, self._PT, self._MT, self.size, self._r, self._y, self._ydot,
                     self._esc, self._sigT, True)
        return self._esc

    def stop_command(self):
        """Return the safe command [us] (esc_stop_us on all four ESCs) of candidate 0."""
        return np.full(4, self._P[0, v.G_USSTOP])

    def signal_row(self, n=0):
        """Return the last step's signals of candidate n as an array (order: SIGNAL_NAMES)."""
        return self._sigT[:, n]

    def signals(self):
        """Return the last step's signals as {name: ndarray[N]} (names: SIGNAL_NAMES)."""
        return {name: self._sigT[i].copy() for i, name in enumerate(v.SIGNAL_NAMES)}
