"""`beancal run`, `beancal sweep`, `beancal repose-image` and `beancal bean`: one rig, a grid, a photo, the clump."""
from __future__ import annotations

import argparse
import sys

from calibration.cli.common import (
    IMAGE_SUFFIXES,
    UsageError,
    add_json_option,
    add_run_options,
    check_positive,
    check_repeats,
    input_errors,
    keys_epilog,
    output_file,
    print_json,
    runner_from,
)
from rigs import RIGS
from rigs.contract import package_version


def add_parsers(sub) -> None:
    run = sub.add_parser("run", help="simulate one bench test, repeated with consecutive seeds",
                         description="Simulate one bench test with the paper's defaults, overridden by --set.",
                         epilog=keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("rig", choices=sorted(RIGS), help="which bench test")
    run.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                     help="override a parameter or setup key (repeatable); keys listed below")
    run.add_argument("--seed", type=int, default=0, help="seed of the first repeat (default 0)")
    run.add_argument("--repeats", type=int, default=10, help="number of repeats, seeds seed..seed+N-1 (default 10)")
    add_json_option(run, "one JSON object instead of a table")
    add_run_options(run, jobs_default_text="1, in this process")
    run.add_argument("--image", metavar="OUT.png", help="repose: save the first repeat's side image, annotated")
    run.add_argument("--heap", metavar="OUT.csv", help="repose: save the first repeat's settled heap, one row a bean: "
                                                      "centre x_mm, y_mm, z_mm and orientation quaternion qx..qw")
    run.set_defaults(handler=cmd_run)

    img = sub.add_parser("repose-image", help="angle of repose from a photo of a heap (the paper's image method)",
                         description="The heap is read twice: by brightness (grayscale, Otsu threshold, fill holes, "
                                     "largest outer contour: the paper's method) and by texture (the density of bean "
                                     "edges, which a table, a wall or a shadow has not); a least-squares line on each "
                                     "flank, leaving out the top and the toe. The answer is certain when both read "
                                     "the same heap within 1 deg; otherwise it is flagged uncertain with the reason "
                                     "(give --base-row). The top edge of the photo must show background.")
    img.add_argument("photo", metavar="PHOTO")
    img.add_argument("--base-row", type=int, default=None, metavar="PIXELS",
                     help="the image row (from the top, px) the heap stands on, when you know it: only the part above "
                          "it is measured")
    img.add_argument("--annotate", metavar="OUT.png", help="save the photo with the contour and fitted lines")
    add_json_option(img, "repose_deg and flanks_deg")
    img.set_defaults(handler=cmd_repose_image)

    sweep = sub.add_parser("sweep", help="run a rig over a parameter grid on all cores or a Dask cluster",
                           description="Run a rig over a full grid of --vary keys x --repeats seeds. Finished runs "
                                       "are cached by content, so an interrupted sweep restarted redoes nothing that "
                                       "finished; the tidy CSV has one row a run.",
                           epilog=keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    sweep.add_argument("rig", choices=sorted(RIGS), help="which bench test")
    sweep.add_argument("--vary", action="append", default=[], metavar="KEY=LO:HI:N",
                       help="vary a key over N evenly spaced levels from LO to HI (repeatable: a full grid)")
    sweep.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                       help="fix a parameter or setup key (repeatable)")
    sweep.add_argument("--repeats", type=int, default=10, help="seeds per point, seed..seed+N-1 (default 10)")
    sweep.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    sweep.add_argument("--out", default=None, metavar="FILE.csv", help="results CSV (default beancal-sweep-RIG.csv)")
    add_run_options(sweep)
    add_json_option(sweep, "the per-point summary")
    sweep.set_defaults(handler=cmd_sweep)

    bean = sub.add_parser("bean", help="fit the sphere clump to the bean and report its quality",
                          description="Fit N spheres to the bean (paper's mean size unless set) and report "
                                      "volume, inertia and surface errors and both masses.",
                          epilog=keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    bean.add_argument("--set", dest="assignments", action="append", default=[], metavar="bean.KEY=VALUE",
                      help="override a bean key (bean.length_mm, bean.n_spheres, ...)")
    bean.add_argument("--figure", metavar="OUT.png", help="write a picture of the clump over the bean")
    add_json_option(bean, "one JSON object")
    bean.set_defaults(handler=cmd_bean)


def cmd_run(args) -> int:
    from calibration.data.setups import build, parse_assignment
    from calibration.run.render import format_run_table
    from calibration.run.sweep import repeat
    check_repeats(args.repeats)
    check_positive("--seed", args.seed, 0)
    with input_errors():
        rig, params = build(args.rig, dict(parse_assignment(a) for a in args.assignments))
    runner = runner_from(args, default_jobs=1)
    for option in ("image", "heap"):
        if getattr(args, option) and rig.name != "repose":
            raise UsageError(f"--{option} applies to the repose rig only")
    if args.image:
        output_file(args.image, "--image", IMAGE_SUFFIXES)
    if args.heap:
        output_file(args.heap, "--heap", (".csv",))
    done = repeat(rig, params, list(range(args.seed, args.seed + args.repeats)), runner)
    summary = done.to_dict()
    if args.image and not done.save_heap_image(args.image):
        print("beancal: no successful repose run to draw", file=sys.stderr)
    if args.heap and not done.save_heap(args.heap):
        print("beancal: no successful repose run to save", file=sys.stderr)
    print_json(summary) if args.json else print(format_run_table(summary))
    return 0 if any(o.ok for o in done.observations) else 1


def cmd_repose_image(args) -> int:
    from rigs.image import read_image
    from rigs.photo import measure_photo
    if args.annotate:
        output_file(args.annotate, "--annotate", IMAGE_SUFFIXES)
    with input_errors():
        result = measure_photo(read_image(args.photo), base_row=args.base_row, annotate=args.annotate)
    if args.json:
        print_json({"repose_deg": result["repose_deg"], "flanks_deg": result["flanks_deg"],
                    "height_px": result["height_px"], "base_px": result["base_px"],
                    "base_line_row_px": result["base_line_row_px"], "warnings": result["warnings"],
                    "uncertain": result["uncertain"], "why_uncertain": result["why_uncertain"],
                    "method": result["method"], "readings": result["readings"], "version": package_version()})
    else:
        for warning in result["warnings"]:
            print(f"beancal: warning: {warning}", file=sys.stderr)
        if result["uncertain"]:
            print(f"beancal: warning: uncertain: {result['why_uncertain']}", file=sys.stderr)
        left, right = result["flanks_deg"]
        print(f"angle of repose {result['repose_deg']:.2f} deg (left flank {left:.2f}, right flank {right:.2f}; "
              f"heap {result['height_px']:.0f} px high, {result['base_px']:.0f} px wide; "
              + ("standing on the base line found at row " + str(result["base_line_row_px"])
                 if result["base_line_row_px"] is not None else "no base line in view: its lowest row is its base")
              + ")")
        if args.annotate:
            print(f"annotated image: {args.annotate}")
    return 0


def cmd_sweep(args) -> int:
    from calibration.data.setups import parse_assignment
    from calibration.run.render import format_sweep
    from calibration.run.sweep import parse_vary, sweep
    check_repeats(args.repeats)
    check_positive("--seed", args.seed, 0)
    runner = runner_from(args)
    with input_errors():
        fixed = dict(parse_assignment(a) for a in args.assignments)
        varies = [parse_vary(v) for v in args.vary]
    out = output_file(args.out or f"beancal-sweep-{args.rig}.csv", "--out", (".csv",))
    summary = sweep(args.rig, varies, fixed, runner, repeats=args.repeats, first_seed=args.seed, out_csv=out).to_dict()
    print_json(summary) if args.json else print(format_sweep(summary, RIGS[args.rig].observables))
    return 0 if summary["failed"] < summary["runs"] else 1


def cmd_bean(args) -> int:
    from calibration.clump import bean_report
    from calibration.clump.render import format_bean_model
    from calibration.data.setups import parse_assignment
    if args.figure:
        output_file(args.figure, "--figure", IMAGE_SUFFIXES)
    with input_errors():
        report = bean_report(dict(parse_assignment(a) for a in args.assignments), figure=args.figure).to_dict()
    print_json(report) if args.json else print(format_bean_model(report))
    return 0
