"""What the run and decision figures share: the input error (exit status 2), the libraries'
check, and writing a figure. Imports nothing beyond the standard library, so that a missing numpy
or matplotlib is reported as an InputError rather than an ImportError."""
import importlib
import os


class InputError(Exception):
    """Bad input: reported with exit status 2."""


def load_libraries():
    """Check that numpy and matplotlib import (matplotlib on the Agg backend), or explain which
    Debian package is missing. The figure modules import them, so they are imported after this."""
    try:
        importlib.import_module("numpy")
    except ImportError:
        raise InputError("numpy is not installed for this interpreter: "
                         "apt-get install python3-numpy (and run with /usr/bin/python3)")
    try:
        import matplotlib
        matplotlib.use("Agg")
        importlib.import_module("matplotlib.pyplot")
    except ImportError:
        raise InputError("matplotlib is not installed for this interpreter: "
                         "apt-get install python3-matplotlib (and run with /usr/bin/python3)")


def save(fig, path, dpi):
    """Write fig to path through a temporary name, so no half-written PNG is left behind."""
    import matplotlib.pyplot as plt
    tmp = path + ".tmp"
    fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    os.replace(tmp, path)
    print(path, flush=True)
