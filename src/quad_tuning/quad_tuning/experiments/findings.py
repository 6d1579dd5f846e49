"""
The findings paragraph, generated from the paired tests (never from one episode).

An ordering between two variants is stated only where the paired Wilcoxon test separates them
(p < ALPHA); otherwise they are "not distinguishable". The paper's ordering (Table 5, the sum of
its IAE column) is checked pair by pair the same way.
"""
from quad_tuning.report import AXES, FUZZY_VARIANTS, PAPER_TABLE5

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


def paper_ordering(summary, score='measured'):
    """Return one sentence per neighbour pair of the paper's order: reproduced or not."""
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
        out.append(f'Paper: {a} ({paper_cost[a]:.1f} deg s) better than {b} '
                   f'({paper_cost[b]:.1f} deg s): {verdict}.')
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


def findings(summary):
    """Return the findings sentences of a comparison summary."""
    out = [ordering(summary, score) for score in ('measured', 'true')]
    out += paper_ordering(summary)
    sentence = floor_sentence(summary)
    if sentence:
        out.append(sentence)
    return out
