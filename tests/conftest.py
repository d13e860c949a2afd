import sys

import pytest


@pytest.fixture(autouse=True)
def _close_figures():
    """Plots open pyplot figures (as python-control's do); close them after each test so that a long
    run never reaches matplotlib's 'more than 20 figures' RuntimeWarning (an error under pyproject's
    filterwarnings).  pyplot is not imported here unless a test already did."""
    yield
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close("all")
