"""Rates for progress lines: three significant figures, so a slow evaluator does not read 0/s."""
import math


def format_rate(per_s):
    """
    Return a rate [1/s] as text with three significant figures (thousands separated).

    `,.0f` printed the graph evaluator's 0.33 eval/s as "0"; here it is "0.333", a batch
    evaluator's 41 234.5 eval/s stays "41,234", and 12.345 is "12.3".
    """
    if not math.isfinite(per_s):
        return str(per_s)
    if per_s == 0:
        return '0'
    digits = max(0, 2 - math.floor(math.log10(abs(per_s))))
    return f'{per_s:,.{digits}f}'
