"""Example skill policies written outside semloco, as a researcher's own package would be.

Each module has a factory a benchmark names by spec (``semloco_examples.colour_rule:make``);
put this folder on ``PYTHONPATH`` (or ``pip install`` your own package) and run, e.g.::

    PYTHONPATH=examples semloco bench trail --trail mixed_short \
        --policies fixed-slow,semloco_examples.colour_rule:make?green_speed_mps=0.6
"""
