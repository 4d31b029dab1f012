"""The batch harness (paper section V): many runs of SemaFORR and SemaFORR-A, and their tables.

Not a service: `runner` starts each run as its own `semaforr run` process (no pickle crosses
a process boundary; every run leaves a JSON file), and `report` rebuilds the tables from those
files alone.
"""
