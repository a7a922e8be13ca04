"""A campaign in shards over a thread pool, merged: the same as one run.

Each shard `(i, n)` runs the experiments k with k mod n = i, with the seeds
the whole campaign gives them, so the merged result is bit for bit the one
run's. The simulations release the GIL, so the shards of a thread pool run
in parallel; the same pattern works with Dask (`client.submit(ispkit.run,
...)`, each worker loading the scenario) or a process pool.

Run it from the repository's root as a script, or paste it into a notebook:

    python crates/ispkit-py/examples/sharded_campaign.py
"""

import os
import time
from concurrent.futures import ThreadPoolExecutor

import ispkit

scenario = ispkit.Scenario.load("scenarios/cb1-pa.toml")
experiments, shards = 40, 4
# One thread per shard, each campaign on one thread of its own.
started = time.perf_counter()
with ThreadPoolExecutor(max_workers=min(shards, os.cpu_count() or 1)) as pool:
    parts = list(pool.map(
        lambda i: ispkit.run(scenario, experiments=experiments, shard=(i, shards), threads=1),
        range(shards),
    ))
merged = ispkit.merge(parts)
sharded_s = time.perf_counter() - started

started = time.perf_counter()
whole = ispkit.run(scenario, experiments=experiments)
whole_s = time.perf_counter() - started

print(f"{shards} shards: {[len(p.experiments) for p in parts]} experiments, {sharded_s:.2f} s")
print(f"one run:  {whole_s:.2f} s")
print(f"merged isolation {merged.isolation_percent:.6f} %, one run {whole.isolation_percent:.6f} %")
assert merged.to_json() == whole.to_json(), "the merged campaign differs from one run"
print("identical, bit for bit")
