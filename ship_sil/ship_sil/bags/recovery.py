"""Recover a damaged bag (e.g. its recorder was killed): salvage every complete chunk.

Usage: python scripts/recover_bag.py BAG [--out DIR]   (default DIR: BAG_recovered)

Writes a new, valid bag (metadata.yaml + .mcap) with every message of every complete chunk
and reports how many messages were recovered and, when the bag names its scenario, how many
of the planned ones are missing. The damaged bag is left as it is.
"""

import argparse
import json
from pathlib import Path
import sys

from ship_sil.bags.mcap_io import BagError, recover


def main(argv=None) -> int:
    """Recover the bag of the command line; return the exit code (2: bad input, one line)."""
    p = argparse.ArgumentParser(prog='recover_bag.py', description=__doc__.splitlines()[0])
    p.add_argument('bag', type=Path)
    p.add_argument('--out', type=Path)
    args = p.parse_args(argv)
    out = args.out or args.bag.with_name(args.bag.name + '_recovered')
    try:
        report = recover(args.bag, out)
    except BagError as exc:
        print(f'recover_bag: {exc}', file=sys.stderr)
        return 2
    total = sum(report['recovered'].values())
    tail = 'the incomplete tail was dropped' if report['incomplete_tail'] else \
        'the file was complete'
    print(f'recover_bag: {total} messages recovered into {out} ({tail})')
    for topic, n in sorted(report['recovered'].items()):
        lost = report.get('not_recovered', {}).get(topic)
        extra = f', {lost} of the {report["planned_per_topic"]} planned missing' \
            if lost is not None else ''
        print(f'  {topic:<32} {n:7d} recovered{extra}')
    (out / 'recovery.json').write_text(json.dumps(report, indent=2) + '\n')
    return 0
