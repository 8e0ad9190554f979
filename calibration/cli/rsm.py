"""`beancal rsm fit`: a quadratic response surface and its ANOVA on any design table."""
from __future__ import annotations

from calibration.cli.common import add_json_option, input_errors, output_dir, print_json


def add_parsers(sub) -> None:
    rsm = sub.add_parser("rsm", help="response-surface statistics on design tables")
    rsm_sub = rsm.add_subparsers(dest="rsm_command", required=True, metavar="ACTION")
    fit = rsm_sub.add_parser("fit", help="fit a full quadratic model with a Design-Expert-style ANOVA",
                             description="Fit y = b0 + sum bi xi + sum bij xi xj + sum bii xi^2 to a CSV design "
                                         "table; partial sums of squares in coded units, lack of fit against "
                                         "pure error from replicated runs.")
    fit.add_argument("table", metavar="TABLE.csv", help="CSV with a header; lines starting with # are comments")
    fit.add_argument("--factors", required=True, metavar="COL,COL,...", help="factor columns, in order (A, B, C, ...)")
    fit.add_argument("--response", required=True, metavar="COL", help="response column")
    add_json_option(fit, "coefficients, coded coefficients and ANOVA")
    fit.add_argument("--plots", metavar="DIR", help="write surface/contour and diagnostic PNGs here")
    fit.set_defaults(handler=cmd_rsm_fit)


def cmd_rsm_fit(args) -> int:
    from calibration.paper.render import format_fit
    from calibration.paper.rsm_fit import rsm_fit
    if args.plots:
        output_dir(args.plots, "--plots")
    with input_errors():
        factors = [f.strip() for f in args.factors.split(",") if f.strip()]
        fit = rsm_fit(args.table, factors, args.response)
    if args.plots:
        from calibration.paper.figures import rsm_fit_figures
        fit = rsm_fit_figures(fit, args.plots)
    print_json(fit.to_dict()) if args.json else print(format_fit(fit))
    return 0
