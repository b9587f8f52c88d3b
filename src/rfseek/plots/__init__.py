"""Figures: thin faces over the library, imported lazily by the commands that draw them.

Everything here draws on a ``matplotlib.figure.Figure`` it is given or creates itself, never
on pyplot's global state, so it is safe in threads and with any backend.
"""
