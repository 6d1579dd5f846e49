"""Progress rates keep three significant figures (issue 19, item 4: "0 eval/s")."""
import io
import time

import numpy as np
import pytest

from quad_tuning.rates import format_rate


@pytest.mark.parametrize('rate,text', [
    (0.333333, '0.333'), (0.0456, '0.0456'), (1.0, '1.00'), (12.345, '12.3'),
    (999.4, '999'), (41234.5, '41,234'), (0.0, '0'), (float('inf'), 'inf')])
def test_three_significant_figures(rate, text):
    assert format_rate(rate) == text


def test_tuner_progress_line_shows_a_slow_evaluator_rate():
    from quad_tuning.tune import Progress
    lines = []
    progress = Progress('pid', 10, stream=io.StringIO(), every_s=0.0, sink=lines.append)
    progress.start = time.monotonic() - 3.0          # 1 evaluation in 3 s: the graph evaluator
    progress(0, np.array([60.0]), 1)
    assert ' 0.333 eval/s' in lines[0], lines[0]
