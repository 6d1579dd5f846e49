"""The mixer's supply voltage: measured battery readings in the law, and when they are used."""
import math

import numpy as np
import pytest

from quad_attitude_control.law import AttitudeLaw
from quad_attitude_control.params import VARIANTS
from quad_attitude_control.supply import check, SupplyVoltage


def _fly(law, steps=200, seed=3):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(steps):
        r = np.array([0.2, -0.1, 0.3]) * (k > 20)
        y = rng.normal(0.0, 0.05, 3)
        out.append(law.step(r, y, rng.normal(0.0, 0.2, 3)).copy())
    return np.array(out)


@pytest.mark.parametrize('variant', VARIANTS)
def test_a_measured_voltage_is_the_law_configured_with_it(variant):
    # Halfway through a flight the supply drops to 14.2 V: from then on the law is, to the
    # bit, the same law reconfigured with battery_v 14.2 (memories kept, speed limits follow).
    measured, reference, nominal = AttitudeLaw(variant), AttitudeLaw(variant), AttitudeLaw(variant)
    for law in (measured, reference, nominal):
        _fly(law, 50)
    measured.set_supply_voltage(14.2)
    reference.configure({'battery_v': 14.2})
    measured_tail, reference_tail = _fly(measured, 150, seed=4), _fly(reference, 150, seed=4)
    assert np.array_equal(measured_tail, reference_tail)
    assert measured.supply_voltage() == 14.2 and measured.params()['battery_v'] == 16.8
    assert np.array_equal(measured._P, reference._P)
    # A lower voltage needs wider pulses for the same speeds.
    assert np.mean(measured_tail) > np.mean(_fly(nominal, 150, seed=4))


def test_configure_returns_to_battery_v_and_bad_voltages_are_refused():
    law = AttitudeLaw('pid')
    law.set_supply_voltage(13.0)
    law.configure({'battery_v': 16.0})
    assert law.supply_voltage() == 16.0
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='supply voltage'):
            law.set_supply_voltage(bad)
    assert law.supply_voltage() == 16.0


def test_readings_are_low_passed_and_fall_back_to_battery_v():
    s = SupplyVoltage('measured', 16.8, timeout_s=3.0, filter_s=2.0)
    assert s.state(0.0) == (16.8, 'battery_v (no battery reading)', False)
    s.reading(15.0, 0.0)
    assert s.state(0.5)[:2] == (15.0, 'measured')          # the first reading is taken as is
    s.reading(14.0, 1.0)                                   # one second later, tau 2 s
    volts, why, warn = s.state(1.0)
    assert volts == pytest.approx(15.0 - (1 - math.exp(-0.5)) * 1.0) and not warn
    s.reading(math.nan, 1.5)                               # ignored
    assert s.state(1.5)[0] == volts
    volts, why, warn = s.state(4.5)                        # 3.5 s after the last reading
    assert volts == 16.8 and warn and '3.5 s old' in why
    s.reading(13.5, 5.0)                                   # after a gap: taken as is again
    assert s.state(5.0)[0] == 13.5
    s.reading(3.3, 6.0)                                    # a wrong divider
    volts, why, warn = s.state(6.0)
    assert volts == 16.8 and warn and '3.30 V is outside' in why
    s.reading(13.4, 7.0)
    assert s.state(7.0)[1] == 'measured'
    s.configure('fixed', 16.8, 3.0, 2.0)
    assert s.state(7.0) == (16.8, 'battery_v (battery_source fixed)', False)


def test_parameter_checks_say_why():
    assert check('battery_source', 'measured') is None
    assert 'one of measured, fixed' in check('battery_source', 'adc')
    assert check('battery_timeout_s', 3.0) is None
    assert 'within 0.1 .. 60 s' in check('battery_timeout_s', 0.0)
