"""
The gains every experiment flies: the file the controller loads for a variant.

config/tuned/<variant>.yaml, else the variant's preset (quad_attitude_control.gain_sources, the
controller's default gains_search_path). The demo, the comparison, the floor, the calibration and
the robustness study all read them from here, so none of them imports another for it.
"""
from quad_attitude_control import gain_sources
from quad_attitude_control.paths import config_dir
from quad_tuning.outputs import load_parameter_file


def gains_file(variant):
    """
    Return (path, tuned?) of the file the controller loads for `variant` (gain_sources).

    The default gains_search_path: config/tuned/<variant>.yaml, else the preset; raises
    gain_sources.GainsError (a ValueError) with one sentence when there is none.
    """
    path, _ = gain_sources.load(variant, gain_sources.DEFAULT_SEARCH_PATH)
    return path, path.parent.resolve() == (config_dir() / 'tuned').resolve()


def gains(variant):
    """Return (params, file, tuned?) of a variant's gains: config/tuned/, else the preset."""
    path, tuned = gains_file(variant)
    return load_parameter_file(path), path, tuned
