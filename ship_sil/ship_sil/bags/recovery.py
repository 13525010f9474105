"""Recover a damaged bag (e.g. its recorder was killed): salvage every complete chunk.

Usage: python scripts/recover_bag.py BAG [--out DIR]   (default DIR: BAG_recovered)
       python scripts/recover_bag.py BAG --in-place

Writes a new, valid bag (metadata.yaml + .mcap) with every message of every complete chunk
and reports how many messages were recovered and, when the bag names its scenario, how many
of the planned ones are missing. The damaged bag is left as it is. ``--in-place`` instead
cuts the bag's own file after its last complete chunk and ends it there (no copy: works on a
full disk). A full disk is said in one line, with what is free and where else to go.
"""

import argparse
import json
from pathlib import Path
import sys

from ship_sil.bags.mcap_io import BagError, recover, seal


def main(argv=None) -> int:
    """Recover the bag of the command line; return the exit code (2: bad input, one line)."""
    p = argparse.ArgumentParser(prog='recover_bag.py', description=__doc__.splitlines()[0])
    p.add_argument('bag', type=Path)
    p.add_argument('--out', type=Path, help='directory of the recovered bag (default: '
                   'BAG_recovered; on another filesystem when this one is full)')
    p.add_argument('--in-place', action='store_true', help='end the damaged bag itself after '
                   'its last complete chunk instead of copying it (needs no free space)')
    args = p.parse_args(argv)
    if args.in_place and args.out:
        p.error('--in-place and --out: choose one')
    out = args.bag if args.in_place else \
        (args.out or args.bag.with_name(args.bag.name + '_recovered'))
    try:
        report = seal(args.bag) if args.in_place else recover(args.bag, out)
    except BagError as exc:
        print(f'recover_bag: {exc}', file=sys.stderr)
        return 2
    total = sum(report['recovered'].values())
    tail = 'the incomplete tail was dropped' if report['incomplete_tail'] else \
        'the file was complete'
    where = f'in place in {out}' if args.in_place else f'into {out}'
    print(f'recover_bag: {total} messages recovered {where} ({tail})')
    for topic, n in sorted(report['recovered'].items()):
        lost = report.get('not_recovered', {}).get(topic)
        extra = f', {lost} of the {report["planned_per_topic"]} planned missing' \
            if lost is not None else ''
        print(f'  {topic:<32} {n:7d} recovered{extra}')
    try:
        (out / 'recovery.json').write_text(json.dumps(report, indent=2) + '\n')
    except OSError as exc:
        (out / 'recovery.json').unlink(missing_ok=True)
        print(f'recover_bag: the bag is complete; its report recovery.json could not be '
              f'written ({exc.strerror})', file=sys.stderr)
    return 0
