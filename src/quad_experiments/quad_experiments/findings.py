"""
The findings paragraph, generated from the paired tests (never from one episode).

An ordering between two variants is stated only where the paired Wilcoxon test separates them
(p < ALPHA); otherwise they are "not distinguishable". The paper's ordering (Table 5, the sum of
its IAE column) is checked pair by pair the same way.
"""
from quad_experiments.report import AXES, FUZZY_VARIANTS, PAPER_TABLE5

from .comparison import find_pair

SCORE_TEXT = {'measured': 'on the measured signal (Eq. 38, what the paper\'s HIL saw)',
              'true': 'on the true attitude (simulation only)'}


def _p(p):
    return f'p = {p:.2g}'


def _pair_text(row):
    a, b = row['a'], row['b']
    d = row['diff']
    if row['separated']:
        win, lose = (a, b) if row['better'] == 'a' else (b, a)
        wins = row['wins'] if row['better'] == 'a' else row['losses']
        return (f'{win} is better than {lose} by {abs(d["mean"]):.2f} ± {d["half"]:.2f} deg s '
                f'({_p(row["p"])}, lower on {wins}/{row["seeds"]} seeds)')
    return f'{a} and {b} are not distinguishable ({_p(row["p"])}, {row["wins"]}/{row["seeds"]})'


def ordering(summary, score):
    """Return one sentence: the variants by mean cost, each neighbour pair as the test says."""
    variants = summary['variants']
    order = sorted(variants, key=lambda v: variants[v]['cost'][score]['mean'])
    parts = [_pair_text(find_pair(summary, score, a, b)) for a, b in zip(order, order[1:])]
    n = variants[order[0]]['cost'][score]['n']
    text = SCORE_TEXT[score]
    return f'{text[0].upper() + text[1:]}, over {n} held-out seeds: ' + '; '.join(parts) + '.'


def paper_ordering(summary, score='measured', scope=None):
    """
    Return one sentence per neighbour pair of the paper's order: reproduced or not.

    `scope` names the scenario and stand the summary was flown on; every verdict holds there
    only (DESIGN §6), and the sentence says so.
    """
    variants = [v for v in FUZZY_VARIANTS if v in summary['variants']]
    if len(variants) < 2:
        return []
    paper_cost = {v: sum(PAPER_TABLE5[v][a][0] for a in AXES) for v in variants}
    order = sorted(variants, key=paper_cost.get)
    out = []
    for a, b in zip(order, order[1:]):
        row = find_pair(summary, score, a, b)
        if not row['separated']:
            verdict = f'not distinguishable here ({_p(row["p"])})'
        elif row['better'] == 'a':
            verdict = f'reproduced ({_p(row["p"])})'
        else:
            verdict = f'reversed: {b} is better here ({_p(row["p"])})'
        where = f' on {scope} only' if scope else ''
        out.append(f'Paper: {a} ({paper_cost[a]:.1f} deg s) better than {b} '
                   f'({paper_cost[b]:.1f} deg s): {verdict}{where}.')
    return out


def floor_sentence(summary):
    """Return how far the best variant is from the floor, or '' without a floor."""
    floor = summary.get('floor')
    if not floor:
        return ''
    variants = summary['variants']
    best = min(variants, key=lambda v: variants[v]['cost']['true']['mean'])
    xf = variants[best]['x_floor']['true']
    return (f"The floor (an upper bound from a local optimiser) is {floor['true']:.2f} deg s on "
            f"the true attitude; the best variant there, {best}, is at {xf['mean']:.3f} ± "
            f"{xf['half']:.3f} × floor.")


def search_caveat(summary, tuned_dir=None):
    """
    Return a sentence naming the variants whose tuned set is not a converged optimum, or ''.

    Read from config/tuned/<variant>.summary.json (the tuner's own record): a refinement that
    stopped at its cap, or GWO runs still improving by > 0.5 deg s over their last quarter.
    A paired test separates two sets of gains; whether the better set shows a better law, or
    a search that went further, these records say.
    """
    import json
    from pathlib import Path
    if tuned_dir is None:
        from quad_attitude_control.paths import config_dir
        tuned_dir = config_dir() / 'tuned'
    open_ = []
    for v in summary['variants']:
        path = Path(tuned_dir) / f'{v}.summary.json'
        if not path.exists():
            continue
        doc = json.loads(path.read_text())
        ref = doc.get('refinement') or {}
        improving = (doc.get('convergence') or {}).get('runs_improving_over_0_5', 0)
        why = []
        if ref and not ref.get('converged', True):
            why.append(f'refinement stopped at its cap of {ref.get("iterations")} iterations')
        if improving:
            why.append(f'{improving}/{doc.get("runs_requested", "?")} GWO runs still improving')
        if why:
            open_.append(f'{v} ({", ".join(why)})')
    if not open_:
        return ''
    return ('The tuned sets of ' + '; '.join(open_) + ' are not converged optima of their '
            'spaces (config/tuned/*.summary.json): a difference between variants may be the '
            "search's, not the law's (docs/tuning.md).")


def findings(summary, scope=None):
    """Return the findings sentences of a comparison summary (flown on `scope`)."""
    out = [ordering(summary, score) for score in ('measured', 'true')]
    out += paper_ordering(summary, scope=scope)
    caveat = search_caveat(summary)
    if caveat:
        out.append(caveat)
    sentence = floor_sentence(summary)
    if sentence:
        out.append(sentence)
    return out
