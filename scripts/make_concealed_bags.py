#!/usr/bin/env python3
"""Write the concealed-effect campaigns of issue 5 (recordings of a truth vessel the twin does not know).

    python scripts/make_concealed_bags.py                      # all cases, full trials, into bags/concealed/
    python scripts/make_concealed_bags.py --quick --out /tmp/c # short trials (seconds)
    python scripts/make_concealed_bags.py --case wtiv_gm_error --overwrite
    python scripts/make_concealed_bags.py --list

Each case writes ``<out>/<case>/<trial>/`` (recording/1 rosbag2 directories whose /vessel/description
is the twin's vessel file) and ``<out>/<case>.truth.json`` (the answer, which the diagnosis tool must
never read; ``<out>/README.md`` says so).  Deterministic: the same --seed gives byte-identical bags.
Run from the repository root with the project's venv (``source scripts/env.sh``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for sub in ("ros_ws/src/vtwin", "ros_ws/src/vtwin_recording"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

from vtwin.base.errors import VtwinError  # noqa: E402

from vtwin_recording.campaign import default_cases, generate_campaign  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bags" / "concealed", help="campaign directory")
    ap.add_argument("--case", action="append", dest="cases", metavar="ID",
                    help="only this case (repeatable; default: all)")
    ap.add_argument("--quick", action="store_true", help="short trials (for tests): seconds of wall time")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and biases (default 0)")
    ap.add_argument("--overwrite", action="store_true", help="replace existing case directories")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    args = ap.parse_args(argv)
    cases = default_cases()
    if args.list:
        for c in cases.values():
            print(f"{c.id:32s} {c.vessel:11s} {c.effect}")
        return 0
    t0 = time.perf_counter()
    try:
        res = generate_campaign(args.out, cases=args.cases, quick=args.quick, seed=args.seed,
                                overwrite=args.overwrite, log=lambda s: print(s, flush=True))
    except VtwinError as exc:
        print(f"make_concealed_bags: error: {exc}", file=sys.stderr)
        return 2
    size = sum(f.stat().st_size for r in res for p in r.recordings for f in p.iterdir())
    print(f"{len(res)} cases, {sum(len(r.recordings) for r in res)} recordings ({size / 1e6:.0f} MB) in "
          f"{args.out} in {time.perf_counter() - t0:.0f} s; truth files: <dir>.truth.json (never give them "
          "to the diagnosis tool)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
