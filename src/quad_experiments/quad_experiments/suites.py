"""
The members a comparison is stated on: training-suite and validation-suite scenarios x stands.

An ordering holds on a scenario and a stand, never in general (DESIGN §6, "Scope and
attribution"), so the scope study flies every variant on each member of the training suite
(config/suites/train.yaml, what the default protocol tunes on) and of the validation suite
(config/suites/validation.yaml, what it never sees), and reports the two groups separately.
The suites are quad_tuning.suite's data, read with its loader.
"""
from dataclasses import dataclass, field

from quad_tuning import suite

GROUPS = ('train', 'validation')


@dataclass
class Member:
    """One scenario flown on one stand: its label, group and flat plant parameters."""

    group: str                    # 'train' | 'validation'
    scenario: str                 # a config/scenarios name
    plant_name: str
    plant_params: dict = field(default_factory=dict)

    @property
    def label(self):
        """Return '<scenario>@<plant>' (the member's name in tables, as quad_tuning.suite)."""
        return f'{self.scenario}@{self.plant_name}'


def load_group(group, base, source=None):
    """
    Return (members, identity) of one group on the stand `base` (flat plant parameters).

    `source`: a suite name or YAML path for quad_tuning.suite (default: the group's name);
    identity is the suite's describe() (name, file, sha256, members) and `not_compared`: the
    members whose stop is by design (stop_until_s > 0, saturating_gust: every flight touches
    the stop, so the cost is the envelope's penalty for all; the acceptance judges them).
    """
    if group not in GROUPS:
        raise ValueError(f'unknown suite group {group!r}; use one of {", ".join(GROUPS)}.')
    loaded = suite.load_suite(source or group)
    members = [Member(group, m.scenario.name, m.plant_name, m.plant_params(base))
               for m in loaded.members if m.stop_until_s <= 0.0]
    identity = loaded.describe()
    identity['not_compared'] = [m.label for m in loaded.members if m.stop_until_s > 0.0]
    return members, identity


def load_members(base, groups=GROUPS, sources=None):
    """Return (members of every group in order, {group: identity})."""
    sources = sources or {}
    members, identity = [], {}
    for g in groups:
        ms, ident = load_group(g, base, sources.get(g))
        members += ms
        identity[g] = ident
    return members, identity
