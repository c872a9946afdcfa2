"""Campaign throughput: scenes per second on 1 and 2 local workers and a 2-worker Dask cluster.

The same campaign (config/campaigns/montecarlo.yaml, the first ``--scenes`` scenes of
60 s) runs four ways: in this process (1 worker), in 2 spawned local worker processes
(the pool's start-up included), on a 2-worker ``distributed.LocalCluster`` of processes
(``processes=True``, one thread each; the cluster is started before the clock starts, as
a cluster is there before a campaign) and, for reference, on a LocalCluster of 2 threads in
this process (``processes=False``, which the GIL serialises). Every way gives the same rows;
this is checked. The four ways take turns for ``--repeat`` rounds and each keeps its best
round, which filters out most of what other load on the machine does to a round (the load
averages before and after are recorded).

Run: python -m benchmarks.campaign [--scenes 40] [--repeat 3].
Writes benchmarks/results/campaign.json.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import tempfile
import time
from typing import Any, Dict

from benchmarks.stamped import CONFIG, result_path, ROOT, write_stamped
from distributed import LocalCluster
from vfo_avoid_ros.evaluation.campaign import load_campaign, ROW_METRICS, run_campaign

CAMPAIGN = CONFIG / 'campaigns' / 'montecarlo.yaml'


def timed(campaign: Any, out: Path, **how: Any) -> Dict[str, Any]:
    t0 = time.perf_counter()
    result = run_campaign(campaign, out, overwrite=True, **how)
    wall = time.perf_counter() - t0
    assert result.complete
    return {'wall_s': round(wall, 3), 'scenes_per_s': round(campaign.scenes / wall, 3),
            'rows': [{k: r[k] for k in ROW_METRICS} for r in result.rows]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=40)
    parser.add_argument('--repeat', type=int, default=3, help='rounds; the best counts')
    parser.add_argument('--out', type=Path, default=result_path('campaign'))
    args = parser.parse_args()
    campaign = load_campaign(CAMPAIGN, args.scenes)
    ways: Dict[str, Dict[str, Any]] = {}
    load_before = os.getloadavg()

    def keep(name: str, way: Dict[str, Any]) -> None:
        rounds = ways.get(name, {}).get('rounds_scenes_per_s', []) + [way['scenes_per_s']]
        if name not in ways or way['scenes_per_s'] > ways[name]['scenes_per_s']:
            ways[name] = way
        ways[name]['rounds_scenes_per_s'] = rounds

    reference = None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for _ in range(max(1, args.repeat)):
            round_ways = {'local_1_worker': timed(campaign, tmp / 'w1', workers=1),
                          'local_2_workers': timed(campaign, tmp / 'w2', workers=2)}
            for name, processes in (('dask_localcluster_2_processes', True),
                                    ('dask_localcluster_2_threads', False)):
                t0 = time.perf_counter()
                with LocalCluster(n_workers=2, threads_per_worker=1, processes=processes,
                                  dashboard_address=None) as cluster:
                    started = time.perf_counter() - t0
                    round_ways[name] = timed(campaign, tmp / name,
                                             scheduler=cluster.scheduler_address)
                round_ways[name]['cluster_start_s'] = round(started, 3)
            for name, way in round_ways.items():
                rows = way.pop('rows')
                reference = rows if reference is None else reference
                assert rows == reference, f'{name} gave other rows'
                keep(name, way)
    serial = ways['local_1_worker']['scenes_per_s']
    for way in ways.values():
        way['speedup'] = round(way['scenes_per_s'] / serial, 2)
    results = {'campaign': str(CAMPAIGN.relative_to(ROOT)), 'scenes': campaign.scenes,
               'scene_duration_s': campaign.generator_args['duration'],
               'cpus': os.cpu_count(), 'same_rows_every_way': True, 'rounds': args.repeat,
               'ways': ways,
               'load_average_1_5_15_min': {'before': [round(v, 2) for v in load_before],
                                           'after': [round(v, 2) for v in os.getloadavg()]}}
    for name, way in ways.items():
        print(f'{name:<32}{way["scenes_per_s"]:>8.2f} scenes/s  x{way["speedup"]:<5}'
              f'({way["wall_s"]} s)')
    write_stamped(args.out, results)


if __name__ == '__main__':
    main()
