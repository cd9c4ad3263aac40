"""The project's command-line programs, one module each (``python scripts/NAME.py --help``).

Installed as a package so that the console entry points of ``pyproject.toml``
(``usar-run-mission``, ``usar-table7``, ...) can call each module's ``main``; every script
shares the options of :mod:`diagrams.cli`.
"""
