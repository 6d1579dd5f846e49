"""
The members a comparison is stated on: training-suite and validation-suite scenarios x stands.

An ordering holds on a scenario and a stand, never in general (DESIGN §6, "Scope and
attribution"), so the scope study flies every variant on each member of the training suite
(config/suites/train.yaml, what the default protocol tunes on) and of the validation suite
(config/suites/validation.yaml, what it never sees), and reports the two groups separately.
The suites are quad_tuning.suite's data; until that loader is installed, FALLBACK names the
scenarios of config/scenarios on the nominal stand (the training group is then `pulse`, the
scenario the committed gains were tuned on).
"""
from dataclasses import dataclass, field

GROUPS = ('train', 'validation')
# Used only where quad_tuning.suite is missing: (scenario, plant name, flat plant overrides).
FALLBACK = {
    'train': (('pulse', 'nominal', {}),),
    'validation': (('yaw_step', 'nominal', {}), ('disturbance_step', 'nominal', {}),
                   ('hold', 'nominal', {}), ('perturbed', 'nominal', {})),
}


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


def suite_module():
    """Return quad_tuning.suite, or None where that loader is not installed yet."""
    try:
        from quad_tuning import suite
    except ImportError:
        return None
    return suite


def load_group(group, base, source=None):
    """
    Return (members, identity) of one group on the stand `base` (flat plant parameters).

    `source`: a suite name or YAML path for quad_tuning.suite (default: the group's name);
    identity is the suite's describe() (name, file, sha256, members), or the fallback's names.
    """
    if group not in GROUPS:
        raise ValueError(f'unknown suite group {group!r}; use one of {", ".join(GROUPS)}.')
    suite = suite_module()
    if suite is None:
        rows = FALLBACK[group]
        members = [Member(group, s, p, dict(base, **o)) for s, p, o in rows]
        return members, {'name': f'{group} (fallback: quad_tuning.suite not installed)',
                         'members': [m.label for m in members]}
    loaded = suite.load_suite(source or group)
    members = [Member(group, m.scenario.name, m.plant_name, m.plant_params(base))
               for m in loaded.members]
    return members, loaded.describe()


def load_members(base, groups=GROUPS, sources=None):
    """Return (members of every group in order, {group: identity})."""
    sources = sources or {}
    members, identity = [], {}
    for g in groups:
        ms, ident = load_group(g, base, sources.get(g))
        members += ms
        identity[g] = ident
    return members, identity
