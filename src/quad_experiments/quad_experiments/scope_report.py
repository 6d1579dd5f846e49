"""
The scope study as tables and findings (scope.run's record -> Markdown, sentences).

Every sentence names the members it holds on: the paper's ordering pair by pair per group of
members (training suite, validation suite), what each mechanism adds, and the paper's claim
"the nonlinear gain dominates, the adaptation complements" tested on the set that has both.
A cell "m ± h" is a mean over the held-out seeds and the half width of its 95 % t interval.
"""
from quad_experiments.report import AXES

from .suites import GROUPS

GROUP_TEXT = {'train': 'training suite', 'validation': 'validation suite'}
SIGN = {'reproduced': 'reproduced', 'reversed': 'reversed', 'not distinguishable': 'n.d.'}


def _table(head, rows):
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def _pm(ci, digits=2):
    return f"{ci['mean']:.{digits}f} ± {ci['half']:.{digits}f}"


def _pct(x, digits=1):
    return 'n/a' if x is None else f'{x:+.{digits}f}'


def variants_of(doc):
    """Return the variants of the study (the flown sets that are not cuts)."""
    return [k for k in doc['settings']['sets'] if '/' not in k]


def _cell(summary, score):
    """Return 'm ± h', with the episodes lost (non-finite or pinned: the penalty) if any."""
    ci = summary['cost'][score]
    lost = ci['n'] - summary['completed']
    return _pm(ci) + (f" (lost {lost}/{ci['n']})" if lost else '')


def matrix_table(doc, group, score='measured'):
    """Return the member x variant table of one group: J mean ± CI, the ordering, the paper's."""
    variants = variants_of(doc)
    head = ['member'] + [f'{v} J [deg s]' for v in variants] + [
        'ordering (paired, p < 0.05; ≈ not separated)', "paper's pairs (best first)"]
    rows = []
    for m in doc['members']:
        if m['group'] != group:
            continue
        cost = m['summary']['variants']
        order = m['ordering'] if score == 'measured' else m['ordering_true']
        paper = ', '.join(SIGN[p['verdict']] for p in m['paper'])
        rows.append([m['label']] + [_cell(cost[v], score) for v in variants]
                    + [order['text'], paper])
    return _table(head, rows)


def attribution_columns(doc):
    """Return the (set, cut) pairs of the study in their flown order."""
    return [tuple(k.split('/')) for k in doc['settings']['sets'] if '/' in k]


def attribution_table(doc):
    """Return member x (set, cut): J(set) - J(set, cut off) [deg s] (95 % CI), Wilcoxon p."""
    cols = attribution_columns(doc)
    head = ['member'] + [f'{v}: {c} [deg s]' for v, c in cols]
    rows = []
    for m in doc['members']:
        by = {(r['set'], r['cut']): r for r in m['attribution']}
        cells = []
        for key in cols:
            r = by[key]['cost']
            d = r['diff']
            cells.append(f"{d['mean']:+.2f} ± {d['half']:.2f} (p {r['p']:.2g})")
        rows.append([f"{m['label']} ({m['group']})"] + cells)
    return _table(head, rows)


def cuts_table(doc, group=None):
    """Return every variant's cut against it2_fopid per axis [%]: ours ± CI | paper Table 5."""
    head = ['member', 'variant'] + [f'{a} IAE cut [%] ours / paper' for a in AXES] + [
        'cost cut [%] ours / paper', "floor's bound on any cut [%]"]
    rows = []
    for m in doc['members']:
        if group and m['group'] != group:
            continue
        for v, c in m['cuts'].items():
            cells = [f"{_pct(c[a]['ours'])} ± {c[a]['half']:.1f} / "
                     f"{_pct(c[a]['paper_table5'])}" for a in AXES]
            cost = c['cost']
            cells.append(f"{_pct(cost['ours'])} ± {cost['half']:.1f} / "
                         f"{_pct(cost['paper_table5'])}")
            bound = cost.get('floor_bound')
            cells.append(_pct(bound) if bound is not None else 'floor not cached')
            rows.append([m['label'], v] + cells)
    return _table(head, rows)


def _n(k, noun):
    return f'{k} {noun}' + ('' if k == 1 else 's')


def _members(labels):
    return ', '.join(labels) if labels else 'none'


def paper_findings(doc):
    """Return one sentence per pair of the paper's order: where it is reproduced, per group."""
    out = []
    first = next(iter(doc['members']), None)
    if first is None:
        return out
    for i, pair in enumerate(first['paper']):
        parts = []
        for g in GROUPS:
            ms = [m for m in doc['members'] if m['group'] == g]
            if not ms:
                continue
            by = {}
            for m in ms:
                by.setdefault(m['paper'][i]['verdict'], []).append(m['label'])
            parts.append(f"on the {GROUP_TEXT[g]} ({_n(len(ms), 'member')}) reproduced on "
                         f"{len(by.get('reproduced', []))} ({_members(by.get('reproduced'))}), "
                         f"reversed on {len(by.get('reversed', []))} "
                         f"({_members(by.get('reversed'))}), not distinguishable on "
                         f"{len(by.get('not distinguishable', []))}")
        out.append(f"Paper: {pair['a']} better than {pair['b']}: " + '; '.join(parts) + '.')
    whole = [m['label'] for m in doc['members']
             if all(p['verdict'] == 'reproduced' for p in m['paper'])]
    out.append("The paper's whole ordering (every neighbour pair separated the paper's way) holds "
               f"on {len(whole)} of {len(doc['members'])} members: {_members(whole)}; a verdict "
               'on the claim holds on those members and stands only.')
    return out


def attribution_findings(doc):
    """Return one sentence per (set, mechanism): on which members it lowers or raises the cost."""
    out = []
    for v, cut in attribution_columns(doc):
        if cut in ('nl_off_k1', 'both_off'):
            continue
        lower, higher, none = [], [], []
        for m in doc['members']:
            r = next(r for r in m['attribution'] if (r['set'], r['cut']) == (v, cut))['cost']
            d = r['diff']
            cell = f"{m['label']} {d['mean']:+.3f} ± {d['half']:.3f}"
            (lower if r['separated'] and r['better'] == 'a' else
             higher if r['separated'] else none).append(cell)
        mech = 'adaptation' if cut == 'ad_off' else 'nonlinear gain'
        out.append(f'{v}: its {mech} (J(set) − J(set, {cut}) [deg s]) lowers the cost on '
                   f"{_n(len(lower), 'member')} ({_members(lower)}), raises it on {len(higher)} "
                   f'({_members(higher)}), no difference on {len(none)}.')
    return out


def claim_findings(doc, variant='adaptive_it2_nl_fopid'):
    """Return the paper's 'nonlinear gain dominant, adaptation complementary' per member."""
    holds, fails = [], []
    for m in doc['members']:
        by = {r['cut']: r['cost'] for r in m['attribution'] if r['set'] == variant}
        if 'ad_off' not in by or 'nl_off' not in by:
            return []
        nl, ad = by['nl_off'], by['ad_off']
        ok = (nl['separated'] and nl['better'] == 'a' and ad['separated']
              and ad['better'] == 'a' and nl['diff']['mean'] < ad['diff']['mean'])
        (holds if ok else fails).append(m['label'])
    return [f"The paper's claim on {variant} (its nonlinear gain lowers the cost, by more than "
            'its adaptation, which lowers it too; both paired-separated) holds on '
            f"{len(holds)} of {len(doc['members'])} members ({_members(holds)})."]


def findings(doc):
    """Return the scope study's findings: the paper's pairs per group, attribution, claim."""
    return paper_findings(doc) + attribution_findings(doc) + claim_findings(doc)


def markdown(doc):
    """Return the scope study as Markdown sections (matrix per group, attribution, cuts)."""
    n = len(doc['settings']['seeds'])
    md = ['## Scope: every variant on every suite member', '',
          f"Held-out noise seeds {doc['settings']['seeds'][0]}..{doc['settings']['seeds'][-1]} "
          f"({n}), the same on every member and set; cost Eq. (38) on the measured signal, "
          'mean ± 95 % CI; orderings from paired Wilcoxon signed-rank tests.', '']
    for g in GROUPS:
        ident = doc['suites'].get(g)
        if not ident:
            continue
        digest = f", sha256 {ident['sha256'][:12]}" if ident.get('sha256') else ''
        md += [f"### {GROUP_TEXT[g].capitalize()}: {ident['name']}{digest}", '',
               matrix_table(doc, g), '']
        if ident.get('not_compared'):
            md += [f"Not compared here: {', '.join(ident['not_compared'])} (its stop is by "
                   "design, so every flight's cost is the envelope's penalty; the tuner's "
                   'acceptance judges its return, docs/tuning.md).', '']
    md += ['### Findings, with their scope', ''] + [f'- {f}' for f in doc['findings']] + ['']
    if attribution_columns(doc):
        md += ['### Attribution: what each mechanism adds (same seeds, paired)', '',
               'J(set) − J(set with the mechanism off) [deg s]: negative = the mechanism lowers '
               'the cost. ad_off: γ_p = γ_d = 0; nl_off: the linear FOPID of the same '
               'parameters, κ = K_i1 + K_i2/2 (the gain at zero error), α = 0, β = 1; '
               'nl_off_k1: K_i2 = 0 (the large-error gain); both_off: the it2_fopid point '
               '(quad_experiments.attribution says why).', '', attribution_table(doc), '']
    md += ['### Cuts against it2_fopid per axis, beside the paper (Table 5)', '',
           'Ours: 100 · mean(IAE − IAE_it2_fopid) / mean(IAE_it2_fopid) ± 95 % half width '
           "(paired); the floor's bound is 100 · (floor − J_it2_fopid) / J_it2_fopid, the "
           'largest cut any controller could reach on that member.', '', cuts_table(doc), '']
    return '\n'.join(md)
