"""``wallforce dem CASE.toml [--out DIR] [--force] [--gif]``: run a DEM case (dem/ package).

Writes summary.json, timeseries.csv (FN, FT per unit width, their running means, station grain content a = φh,
the depth h from it, ū, φ: docs/dem.md), profile<j>.csv, deadzone_steady.csv / deadzone_t.csv (with a wall),
snapshot.png, state_final.npz and, with --gif, animation.gif, atomically (no half-written directory survives
an error or Ctrl-C).
"""

from __future__ import annotations

from pathlib import Path

from .errors import UserError
from .outdir import atomic_output


def register(subparsers) -> None:
    p = subparsers.add_parser("dem", help="run a reduced DEM case (2D soft spheres, numba)")
    p.add_argument("case", help="DEM case file (TOML), e.g. cases/dem/tiny.toml")
    p.add_argument("--out", default=None, help="output directory (default: out/dem/<case name>)")
    p.add_argument("--force", action="store_true", help="replace an existing output directory")
    p.add_argument("--gif", action="store_true", help="also write an animated GIF of the run")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_from_args)


def run_from_args(args) -> int:
    from dem.case import CaseError, load_case, run_case
    from dem.system import DEMInstability

    src = str(args.case)
    try:
        case = load_case(src)
    except CaseError as e:
        raise UserError(str(e), source=src, field=e.field) from None
    out = Path(args.out) if args.out else Path("out") / "dem" / case["case"]["name"]
    try:
        with atomic_output(out, args.force) as stage:
            summary = run_case(case, stage, progress=not getattr(args, "no_progress", False),
                               gif=True if args.gif else None)
    except CaseError as e:
        raise UserError(str(e), source=src, field=e.field) from None
    except DEMInstability as e:
        raise UserError(str(e), source=src) from None
    print(f"{case['case']['name']}: {summary['n_grains']} grains, {summary['n_steps']} steps of "
          f"{summary['dt_s']:.3g} s, {summary['particle_steps_per_s'] / 1e6:.1f} M particle-steps/s -> {out}")
    return 0
