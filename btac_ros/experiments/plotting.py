"""matplotlib for the ``btac`` sub-commands: the file backend is chosen here, once.

Every module that draws a figure takes ``plt`` from here, so no window opens and the
backend is set before pyplot is first imported.
"""
import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ['plt']
