"""
The Arduino's attitude estimate at 50 Hz: delay, bias, white noise and rotor vibration.

Pure numba kernels over a batch, deterministic per candidate: each candidate owns a
xorshift64* state (uint64[N]) seeded from (seed, candidate index) by splitmix64, so candidate i
of a batch draws the same numbers as a batch of one seeded for i (`init_rng(seed, n, first)`).

Sensor state `S` float64[N, NS]: the last MAX_DELAY true samples (roll, pitch, yaw, p, q, r),
newest first, used for the delay (`sensor.delay_samples` = d: the estimate published at t_k is
that of t_{k−d}; d = 1 as the Arduino sends the estimate it finished one period before, d = 2
or 3 a stand with one or two more samples of loop delay: the tuning suites' late stands).
"""
import math

import numpy as np
from numba import njit

from .model import X_PITCH, X_ROLL, X_W1, X_YAW, wrap_angle
from .params import PLANT_INDEX as P

MAX_DELAY = 3      # samples (the range of sensor.delay_samples)
NS = 6 * MAX_DELAY
NOISE = 6          # standard normal draws per sample: attitude and rate of each axis

_NOISE_ATT, _NOISE_RATE = P['sensor.attitude_noise_std'], P['sensor.rate_noise_std']
_BIAS = P['sensor.attitude_bias_roll']   # roll, pitch, yaw biases are consecutive columns
_VIB_ATT, _VIB_RATE = P['sensor.vibration_attitude'], P['sensor.vibration_rate']
_DELAY, _NOISE_ON = P['sensor.delay_samples'], P['sensor.noise']

_MASK64 = (1 << 64) - 1


def _splitmix64(z):
    z = (z + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def init_rng(seed, n, first=0):
    """Return uint64[n] xorshift states of candidates first..first+n−1 for `seed` (never 0)."""
    out = np.empty(n, dtype=np.uint64)
    for k in range(n):
        z = _splitmix64((int(seed) * 0x100000001B3 + first + k) & _MASK64)
        out[k] = z or 0x2545F4914F6CDD1D
    return out


@njit(cache=True, inline='always')
def _uniform(rng, i):
    x = rng[i]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    rng[i] = x
    z = x * np.uint64(0x2545F4914F6CDD1D)
    return ((z >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740993.0)   # in (0, 1)


@njit(cache=True)
def gauss(rng, i):
    """Return one standard normal draw of candidate i (Box-Muller), advancing rng[i]."""
    u1 = _uniform(rng, i)
    u2 = _uniform(rng, i)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def sensor_reset(X, S):
    """Fill the delay line S float64[N, NS] with the current true state (no start transient)."""
    for i in range(X.shape[0]):
        for o in range(0, NS, 6):
            S[i, o], S[i, o + 1], S[i, o + 2] = X[i, X_ROLL], X[i, X_PITCH], X[i, X_YAW]
            S[i, o + 3], S[i, o + 4] = X[i, X_ROLL + 1], X[i, X_PITCH + 1]
            S[i, o + 5] = X[i, X_YAW + 1]


@njit(cache=True)
def sensor_noise(Pp, rng, out):
    """
    Draw one sample's standard normals of every stand into out float64[N, NOISE] (0 if off).

    Columns per axis j: 2j the attitude's draw, 2j + 1 the rate's, in the order sensor_sample
    has always drawn them (advances rng[i] by 12 uniforms per sample, none when noise is off).
    """
    for i in range(rng.shape[0]):
        noisy = Pp[i, _NOISE_ON] >= 0.5
        for j in range(NOISE):
            out[i, j] = gauss(rng, i) if noisy else 0.0


@njit(cache=True)
def noise_table(Pp, rng, n_samples):
    """
    Return float64[n_samples, NOISE]: stand 0's draws (Pp[0], rng[0]), sample by sample.

    rng is not advanced. Stands seeded alike draw alike, so one table serves a batch that
    shares a seed.
    """
    out = np.empty((n_samples, NOISE))
    state = rng[:1].copy()
    for k in range(n_samples):
        sensor_noise(Pp[:1], state, out[k:k + 1])
    return out


@njit(cache=True)
def sensor_apply(Pp, X, S, noise, att_out, rate_out):
    """
    Write the published estimate of every stand into att_out, rate_out float64[N, 3].

    att = true (delayed by sensor.delay_samples) + bias + (σ_att + k_vib,att·ω̄)·n and
    rates = true (delayed) + (σ_rate + k_vib,rate·ω̄)·n with n the standard normal draws
    `noise` float64[N, NOISE] (sensor_noise), or [1, NOISE] shared by every stand, and ω̄ the
    mean rotor speed [rad/s] (vibration grows with rotor speed); yaw wrapped to (−π, π]. Noise
    terms only when sensor.noise is on. Updates the delay line S.
    """
    shared = noise.shape[0] == 1
    for i in range(X.shape[0]):
        g = 0 if shared else i
        now = (X[i, X_ROLL], X[i, X_PITCH], X[i, X_YAW],
               X[i, X_ROLL + 1], X[i, X_PITCH + 1], X[i, X_YAW + 1])
        # samples of delay d: the estimate is slot d - 1 of the line (newest first); 0: now
        o = 6 * (min(max(int(Pp[i, _DELAY] + 0.5), 0), MAX_DELAY) - 1)
        delayed = o >= 0
        wbar = 0.25 * (X[i, X_W1] + X[i, X_W1 + 1] + X[i, X_W1 + 2] + X[i, X_W1 + 3])
        noisy = Pp[i, _NOISE_ON] >= 0.5
        s_att = Pp[i, _NOISE_ATT] + Pp[i, _VIB_ATT] * wbar
        s_rate = Pp[i, _NOISE_RATE] + Pp[i, _VIB_RATE] * wbar
        for j in range(3):
            a = S[i, o + j] if delayed else now[j]
            r = S[i, o + 3 + j] if delayed else now[3 + j]
            a += Pp[i, _BIAS + j]
            if noisy:
                a += s_att * noise[g, 2 * j]
                r += s_rate * noise[g, 2 * j + 1]
            att_out[i, j] = a
            rate_out[i, j] = r
        for c in range(NS - 1, 5, -1):      # shift the line by one sample, then store now
            S[i, c] = S[i, c - 6]
        for j in range(6):
            S[i, j] = now[j]
        att_out[i, 2] = wrap_angle(att_out[i, 2])


@njit(cache=True)
def sensor_sample(Pp, X, S, rng, att_out, rate_out):
    """
    Draw (sensor_noise) and apply (sensor_apply) one sample of every stand.

    Writes att_out, rate_out float64[N, 3]; updates the delay line S and the generators rng
    (uint64[N]).
    """
    noise = np.empty((X.shape[0], NOISE))
    sensor_noise(Pp, rng, noise)
    sensor_apply(Pp, X, S, noise, att_out, rate_out)
