"""Control of inertially stabilized platforms from Python.

The simulator of the paper's turbulence isolation system, its campaigns
and sweeps, the identification of friction models, the real-time
controller run on logged signals, and the paper's procedure end to end,
over the same Rust library as the ``ispkit`` command line, with the same
numbers bit for bit. Arrays come back as numpy float64 arrays; numbers are
in the command line's units (deg/s, deg, V, s).

>>> import ispkit
>>> s = ispkit.Scenario.load("scenarios/cb1-pa.toml")     # doctest: +SKIP
>>> ispkit.run(s).isolation_percent                        # doctest: +SKIP
3.2436...
"""

from ._ispkit import (
    Controller,
    DataError,
    FitError,
    RunResult,
    Scenario,
    ScenarioError,
    SimulationError,
    __version__,
    identify,
    merge,
    reproduce,
    run,
    simulate,
)
from ._ispkit import sweep as _sweep

__all__ = [
    "Controller",
    "DataError",
    "FitError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "identify",
    "merge",
    "reproduce",
    "run",
    "simulate",
    "sweep",
]


def sweep(scenario, keys, experiments=None, threads=None, frame=False):
    """Isolation against numeric scenario keys, as ``ispkit sweep`` runs it.

    ``keys`` maps key paths (``"carrier.yaw.frequency_hz"``) to their
    values; several keys make a grid, the first slowest. Each point is a
    seeded campaign of ``experiments`` experiments (default: the
    scenario's ``experiments.count``) on ``threads`` threads.

    Returns one dict per point: the keys' values, ``isolation_percent``,
    ``isolation_std`` and ``rms_percent`` (the columns of ``sweep.csv``),
    or with ``frame=True`` a pandas DataFrame of them (pandas must be
    installed: ``pip install pandas``). The GIL is released while it runs.
    """
    rows = _sweep(scenario, dict(keys), experiments=experiments, threads=threads)
    if frame:
        import pandas

        return pandas.DataFrame(rows)
    return rows
