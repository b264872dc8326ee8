"""matplotlib for the ``btac`` sub-commands: the file backend is chosen here, once.

Every module that draws a figure takes pyplot from :func:`pyplot`, so no window opens, the
backend is set before pyplot is first imported, and commands that draw nothing never load
matplotlib.
"""


def pyplot():
    """Return ``matplotlib.pyplot`` on the file-only Agg backend."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt
