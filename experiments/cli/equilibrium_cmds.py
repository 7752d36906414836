"""``stanceplan region``, ``test`` and ``margin``: a stance's support region and CM queries."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from .common import (
    UsageError,
    _ensure_parent,
    _nonnegative_float,
    _positive_float,
    _write,
    read_points,
)


def box_help() -> str:
    """Help of ``--box``: units, default, and what happens to bounded and unbounded regions."""
    from equilibrium import BOX_GROWTH_FACTOR
    from equilibrium.tolerances import DEFAULT_BOX_FACTOR

    return (f"initial half-width (m) of the bounding box of the SOCPs (7), centred on the "
            f"contacts (default {DEFAULT_BOX_FACTOR:g} × the contacts' spread, at least 1 m): "
            f"it grows ×{BOX_GROWTH_FACTOR:g} while a bounded region reaches it; a region the "
            "solver certifies unbounded is clipped to it (positions beyond count as outside)")


def unbounded_warning(status, box_half_width: float, centre) -> str | None:
    """The one ``warning:`` line for a region the solver certified unbounded, else None."""
    from equilibrium import RegionStatus

    if status is not RegionStatus.UNBOUNDED:
        return None
    return (f"warning: the support region is unbounded (certified by the solver); it is "
            f"clipped to the box of half-width {box_half_width:g} m around "
            f"({float(centre[0]):g}, {float(centre[1]):g}): CM positions beyond it count as "
            "outside (--box B to widen)")


def add_region(sub, epilog: str) -> None:
    """The ``region`` subcommand's parser."""
    from equilibrium.tolerances import DEFAULT_PROJECT_RELATIVE_EPS

    region = sub.add_parser("region", help="compute a stance's support region (PROJECT)",
                            description="Compute the support region of a stance with PROJECT "
                            "(Bretl & Lall 2008, Fig. 3) and write it as JSON.", epilog=epilog)
    region.add_argument("stance", help="stance file (JSON)")
    region.add_argument("--eps", type=_positive_float("--eps"), default=None,
                        help="area gap area(outer) - area(inner) to reach, m² (default "
                        f"{DEFAULT_PROJECT_RELATIVE_EPS:g} × the initial outer area)")
    region.add_argument("--json", metavar="OUT.json", help="write the region here "
                        "(default: standard output)")
    region.add_argument("--plot", metavar="OUT.png", help="also draw the region as a PNG")
    region.add_argument("--box", type=_positive_float("--box"), default=None, metavar="B",
                        help=box_help())
    region.add_argument("--linearized", type=int, default=None, metavar="K",
                        help="also compute the region with K-sided inscribed friction "
                        "pyramids (drawn in the plot, stored under 'linearized')")


def add_test(sub, epilog: str) -> None:
    """The ``test`` subcommand's parser."""
    from equilibrium.tolerances import (
        DEFAULT_PROJECT_RELATIVE_EPS,
        DEFAULT_TEST_EPS,
        MARGIN_POLYGON_SIDES,
    )

    test = sub.add_parser("test", help="test CM positions for static equilibrium",
                          description="Read CM positions (CSV with header x,y, metres) and "
                          "print x,y,feasible (1 or 0) in input order. With --margin R, "
                          "feasible means the whole disc of radius R around the position is "
                          "certified to be in the support region.", epilog=epilog)
    test.add_argument("stance", help="stance file (JSON)")
    test.add_argument("points", help="CSV file with header x,y ('-' for standard input)")
    test.add_argument("--method", choices=("test-sample", "socp", "project"),
                      default="test-sample", help="TEST-SAMPLE cache (default), one SOCP (8) "
                      "per query, or PROJECT once then lookup in its inner polygon")
    test.add_argument("--eps", type=_positive_float("--eps"), default=None,
                      help=f"ε in m²: TEST-SAMPLE's (default {DEFAULT_TEST_EPS:g}, scaled by "
                      "the stance's size² below 1 m) or PROJECT's area gap (default "
                      f"{DEFAULT_PROJECT_RELATIVE_EPS:g} × the initial outer area)")
    test.add_argument("--box", type=_positive_float("--box"), default=None, metavar="B",
                      help=box_help())
    test.add_argument("--margin", type=_nonnegative_float("--margin"), default=0.0,
                      metavar="R", help="equilibrium margin in m (default 0): the disc of "
                      "radius R must be inside the region (with --method socp: its "
                      f"circumscribed {MARGIN_POLYGON_SIDES}-gon, conservative by "
                      "1/cos(π/N))")


def add_margin(sub, epilog: str) -> None:
    """The ``margin`` subcommand's parser."""
    from equilibrium.tolerances import DEFAULT_MARGIN_ACCURACY, DEFAULT_TEST_EPS

    margin = sub.add_parser("margin", help="certified distance of CM positions to the "
                            "support region's boundary",
                            description="Read CM positions (CSV with header x,y, metres) and "
                            "print x,y,lower,upper in input order: certified bounds (m) on the "
                            "signed distance to the support region's boundary (positive "
                            "inside, negative outside; -inf for an empty region), from "
                            "TEST-SAMPLE's polygons refined until upper - lower <= accuracy.",
                            epilog=epilog)
    margin.add_argument("stance", help="stance file (JSON)")
    margin.add_argument("points", help="CSV file with header x,y ('-' for standard input)")
    margin.add_argument("--accuracy", type=_positive_float("--accuracy"), default=None,
                        metavar="A", help="largest upper - lower, m (default "
                        f"{DEFAULT_MARGIN_ACCURACY:g} × the stance's size)")
    margin.add_argument("--eps", type=_positive_float("--eps"), default=None,
                        help=f"TEST-SAMPLE's ε in m² (default {DEFAULT_TEST_EPS:g}, scaled by "
                        "the stance's size² below 1 m)")
    margin.add_argument("--box", type=_positive_float("--box"), default=None, metavar="B",
                        help=box_help())


def cmd_region(args: argparse.Namespace) -> int:
    """``stanceplan region``."""
    from equilibrium import RegionStatus, Stance, default_box_half_width, linearized_region, project

    stance = Stance.load(args.stance)
    result = project(stance, args.eps, box_half_width=args.box)
    initial_box = args.box if args.box is not None else default_box_half_width(stance)
    doc = result.to_json_dict()
    extra = []
    if args.linearized is not None:
        if args.linearized < 3:
            raise UsageError(f"--linearized must be at least 3, got {args.linearized}")
        lin = linearized_region(stance, args.linearized, box_half_width=args.box)
        doc["linearized"] = {"sides": args.linearized, "status": lin.status.value,
                             "polygon": lin.inner.tolist(), "area": lin.area_inner}
        extra.append((f"linearised, {args.linearized}-sided pyramids", lin.inner))
    text = json.dumps(doc, indent=1)
    summary = (f"region: {result.status.value}, {len(result.inner)} inner vertices, "
               f"area inner {result.area_inner:.6g} m², outer {result.area_outer:.6g} m², "
               f"{result.socps} SOCPs, {result.time:.3f} s")
    if result.status is RegionStatus.UNBOUNDED:
        summary += f", clipped to the box of half-width {result.box_half_width:g} m"
    elif result.box_half_width > initial_box:
        summary += (f", box grown from {initial_box:g} to {result.box_half_width:g} m "
                    "(a bounded region reaching beyond it)")
    if args.json:
        _write(args.json, text + "\n")
        print(summary)
    else:
        print(text)
        print(summary, file=sys.stderr)
    if args.plot:
        from ..plots import plot_region

        _ensure_parent(args.plot)
        plot_region(stance, result, args.plot, extra=extra)
        print(f"plot: {args.plot}", file=sys.stderr if not args.json else sys.stdout)
    return 0


def cmd_test(args: argparse.Namespace) -> int:
    """``stanceplan test``."""
    from equilibrium import PolygonLookup, SocpPerQuery, Stance, TestSampleCache, project

    stance = Stance.load(args.stance)
    points = read_points(args.points)
    margin = args.margin
    start = time.perf_counter()
    warning = None
    if args.method == "test-sample":
        tester = TestSampleCache(stance, args.eps, box_half_width=args.box)
        answers = np.array([tester.contains(p, margin) for p in points], dtype=bool)
        socps = tester.socps
        warning = unbounded_warning(tester.status, tester.approx.box_half_width,
                                    stance.centroid)
    elif args.method == "socp":
        per_query = SocpPerQuery(stance)
        answers = per_query.contains_many(points, margin)
        socps = per_query.socps
    else:
        result = project(stance, args.eps, box_half_width=args.box)
        answers = PolygonLookup.from_project(result, stance).contains_many(points, margin)
        socps = result.socps
        warning = unbounded_warning(result.status, result.box_half_width, stance.centroid)
    elapsed = time.perf_counter() - start
    out = ["x,y,feasible"]
    out.extend(f"{x!r},{y!r},{int(f)}" for (x, y), f in zip(points.tolist(), answers,
                                                            strict=True))
    sys.stdout.write("\n".join(out) + "\n")
    sys.stdout.flush()
    print(f"queries={len(points)} socps={socps} feasible={int(answers.sum())} "
          f"time={elapsed:.4f}s method={args.method}"
          + (f" margin={margin:g}" if margin else ""), file=sys.stderr)
    if warning:
        print(warning, file=sys.stderr)
    return 0


def cmd_margin(args: argparse.Namespace) -> int:
    """``stanceplan margin``."""
    from equilibrium import Stance, TestSampleCache

    stance = Stance.load(args.stance)
    points = read_points(args.points)
    start = time.perf_counter()
    cache = TestSampleCache(stance, args.eps, box_half_width=args.box)
    bounds = [cache.margin(p, args.accuracy) for p in points]
    elapsed = time.perf_counter() - start
    out = ["x,y,lower,upper"]
    out.extend(f"{x!r},{y!r},{b.lower!r},{b.upper!r}"
               for (x, y), b in zip(points.tolist(), bounds, strict=True))
    sys.stdout.write("\n".join(out) + "\n")
    sys.stdout.flush()
    unconverged = sum(not b.converged for b in bounds)
    print(f"queries={len(points)} socps={cache.socps} unconverged={unconverged} "
          f"time={elapsed:.4f}s", file=sys.stderr)
    warning = unbounded_warning(cache.status, cache.approx.box_half_width, stance.centroid)
    if warning:
        print(warning, file=sys.stderr)
    return 0
