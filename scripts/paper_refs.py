"""The paper's measured values drawn on a plot's own axes, for the plotting scripts (plot_csv.py,
plot_sweep.py, plot_grain_size.py): one set of options and one style, so that the paper's marks
read apart from Firn's curves, which keep matplotlib's colours.

  --paper-hline VALUE[:LABEL]       a value (a strength, a residual stress): a black line, dashed,
                                    dotted, dash-dotted for the first, second, third...
  --paper-band LO,HI[:LABEL]        a range or a measured scatter: a grey band (hatched from the
                                    second on)
  --paper-point X,Y[,YERR][:LABEL]  a measured point, with its error bar where YERR is given: a
                                    black diamond

VALUE, LO, HI and Y are in the units of the y axis (after the script's own scaling), unless the
script says otherwise (plot_sweep.py takes the result's units and draws them as its error). Each
mark is labelled "paper: LABEL" in the legend; a label that starts with "paper" already (e.g.
"paper's model: ...") is kept as it is. Cite where the value is in the paper in LABEL or in the doc
that holds the command; where the paper gives a curve's shape and no number, draw nothing.
"""

COLOR = "black"
BAND_COLOR = "0.45"
LINESTYLES = ["--", ":", "-.", (0, (8, 2, 1, 2, 1, 2))]
HATCHES = [None, "///", "\\\\\\", "xx"]
MARKERS = ["D", "s", "^", "v"]


def add_options(ap):
    """Adds the --paper-* options to an argparse parser."""
    g = ap.add_argument_group("the paper's values, drawn in black and grey, labelled 'paper: ...'")
    g.add_argument("--paper-hline", action="append", default=[], metavar="VALUE[:LABEL]",
                   help="the paper's value as a horizontal line (repeatable)")
    g.add_argument("--paper-band", action="append", default=[], metavar="LO,HI[:LABEL]",
                   help="the paper's range or scatter as a shaded band (repeatable)")
    g.add_argument("--paper-point", action="append", default=[], metavar="X,Y[,YERR][:LABEL]",
                   help="the paper's measured point, with a y error bar if YERR is given (repeatable)")


def _split(spec, count, option):
    """'A,B[:LABEL]' -> ([A, B], LABEL): `count` numbers (a tuple: the allowed counts), then a label
    that may itself hold colons."""
    numbers, _, label = spec.partition(":")
    try:
        values = [float(v) for v in numbers.split(",")]
    except ValueError:
        raise SystemExit(f"{option} {spec!r}: expected numbers separated by commas before the ':'")
    if len(values) not in count:
        raise SystemExit(f"{option} {spec!r}: expected {' or '.join(map(str, count))} numbers")
    return values, label.strip()


def legend_label(label):
    if not label:
        return "paper"
    return label if label.lower().startswith("paper") else "paper: " + label


def hline(ax, value, label, k=0):
    """The k-th line of the plot's paper values."""
    ax.axhline(value, color=COLOR, ls=LINESTYLES[k % len(LINESTYLES)], lw=1.4, zorder=3,
               label=legend_label(label))


def band(ax, lo, hi, label, k=0):
    """The k-th band of the plot's paper values, with thin dashed edges so that it shows on a busy
    plot."""
    hatch = HATCHES[k % len(HATCHES)]
    ax.axhspan(min(lo, hi), max(lo, hi), facecolor=BAND_COLOR, alpha=0.22 if hatch is None else 0.12,
               hatch=hatch, edgecolor=COLOR, ls="--", lw=0.8, zorder=0.5, label=legend_label(label))


def point(ax, x, y, yerr, label, k=0):
    ax.errorbar([x], [y], yerr=None if yerr is None else [yerr], fmt=MARKERS[k % len(MARKERS)],
                color=COLOR, mfc="white", mew=1.5, ms=7, capsize=4, zorder=4, label=legend_label(label))


def draw(ax, args, y=lambda v: v):
    """Draws every --paper-* mark of the parsed `args` on `ax`; `y` maps a value as given on the
    command line to the axis' units (the identity unless the script's axis is derived)."""
    for k, spec in enumerate(args.paper_band):
        (lo, hi), label = _split(spec, (2,), "--paper-band")
        band(ax, y(lo), y(hi), label, k)
    for k, spec in enumerate(args.paper_hline):
        (value,), label = _split(spec, (1,), "--paper-hline")
        hline(ax, y(value), label, k)
    for k, spec in enumerate(args.paper_point):
        values, label = _split(spec, (2, 3), "--paper-point")
        x, v = values[0], values[1]
        yerr = None
        if len(values) == 3:
            # The error bar in the axis' units: the distance from the point to its upper end.
            yerr = abs(y(v + values[2]) - y(v))
        point(ax, x, y(v), yerr, label, k)


def legend_below(fig, ax, handles=None, labels=None):
    """The legend below the axes, the figure grown by its height: long labels (the paper's, with their
    sources) then cover no curve. Two columns where the labels are short enough to fit side by side,
    else one. Call before fig.tight_layout()."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    # Firn's entries first, the paper's after them, each in the order drawn.
    order = sorted(range(len(labels)), key=lambda i: labels[i].lower().startswith("paper"))
    handles, labels = [handles[i] for i in order], [labels[i] for i in order]
    width, height = fig.get_size_inches()
    # About 0.058 inch a character at 7.5 pt, plus the handle: two columns of the longest label fit?
    ncol = 2 if 2 * (0.058 * max(len(t) for t in labels) + 0.6) < width else 1
    rows = (len(labels) + ncol - 1) // ncol
    fig.set_size_inches(width, height + 0.17 * rows + 0.25)
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=ncol, fontsize=7.5,
              frameon=False)
