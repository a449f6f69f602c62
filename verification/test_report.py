#!/usr/bin/python3
"""Unit test of verification/report's table of the full runs kept in
verification/archive/<case>/: each run is read by its case's reader
(tbar_softening: N_steady of xi<k>_D80 against the FE with 4 %), in the
case's order, with its error and pass; a run that lost soil through the
free face is no result (as steady_n takes it), a run of another name is
left out, the kept runs' N - w/D is drawn and linked when a PNG path is
given, the known gap is printed under a failing row only, and a failing
quick run does not print the full runs' known gap.

usage: verification/test_report.py   (ctest: vlib_report)"""

import importlib.machinery
import importlib.util
import json
import os
import shutil
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


def load_report():
    loader = importlib.machinery.SourceFileLoader("report", os.path.join(HERE, "report"))
    spec = importlib.util.spec_from_loader("report", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def summary(n_steady, mass_out=0.0, status="completed"):
    return {"status": status, "wall_seconds": 9000.0, "steps": 313000, "threads": 2,
            "build": "test", "results": {"N_steady": n_steady, "final_mass_out": mass_out}}


def main():
    report = load_report()
    failures = []

    def check(name, ok):
        if not ok:
            failures.append(name)
        print("%-66s %s" % (name, "ok" if ok else "FAILED"))

    tmp = tempfile.mkdtemp(prefix="geompm_test_report_")
    try:
        arch = os.path.join(tmp, "archive")
        runs = {"xi50_D80": summary(8.3283),       # -7.4 %: outside 4 %
                "xiinf_D80": summary(9.8474),      # -1.0 %: inside
                "xi10_D80": summary(6.30, 0.5),    # soil left the grid
                "sweep_xi10_D20": summary(6.54)}   # not a full run
        for run, s in runs.items():
            os.makedirs(os.path.join(arch, "tbar_softening", run))
            with open(os.path.join(arch, "tbar_softening", run, "summary.json"), "w") as f:
                json.dump(s, f)
        reader = report.CASES["tbar_softening"].archived
        lines = report.archived_table("tbar_softening", reader, arch)
        rows = [ln for ln in lines if ln.startswith("| xi")]
        check("one row per full run, the sweep's run left out", len(rows) == 3)
        check("rows in the case's order (inf, 50, ..., 10)",
              [r.split(" | ")[0] for r in rows] == ["| xiinf_D80", "| xi50_D80", "| xi10_D80"])
        check("xi95 = inf: its key, -1.0 % and a pass",
              "`N_xinf`" in rows[0] and "-1.0 %" in rows[0] and "| yes |" in rows[0])
        check("xi95 = 50: 8.3283 against 8.99, -7.4 %, fails 4 %",
              "8.3283" in rows[1] and "8.99" in rows[1] and "-7.4 %" in rows[1]
              and "**no**" in rows[1])
        check("soil out of the grid: no value, no pass",
              "| nan |" in rows[2] and "**no**" in rows[2])
        check("the known gap under a failing row", any("What is known" in ln for ln in lines))
        for run in ("xiinf_D80", "xi50_D80"):  # the picture reads the kept series
            with open(os.path.join(arch, "tbar_softening", run, "series.csv"), "w") as f:
                f.write("time,tbar_disp_y,tbar_Ny\n0,0,0\n6,-0.06,9\n12,-0.12,8.5\n")
        shutil.rmtree(os.path.join(arch, "tbar_softening", "xi10_D80"))
        png = os.path.join(tmp, "kept.png")
        lines = report.archived_table("tbar_softening", reader, arch, png, tmp)
        check("with a PNG path: the kept runs drawn and linked",
              os.path.getsize(png) > 1000 and "![tbar_softening kept runs](kept.png)" in lines)

        shutil.rmtree(os.path.join(arch, "tbar_softening", "xi50_D80"))
        lines = report.archived_table("tbar_softening", reader, arch)
        check("all rows pass: no known gap", not any("What is known" in ln for ln in lines))
        check("no reader or no folder: no table",
              report.archived_table("tbar_softening", None, arch) == [] and
              report.archived_table("tbar_rate", reader, arch) == [])

        quick = {"case": "tbar_softening", "mode": "quick", "pass": False, "checks": []}
        check("a failing quick run: no known gap of the full runs",
              not any("What is known" in ln for ln in report.case_table(quick)))
        full = dict(quick, mode="full")
        check("a failing full run: its known gap",
              any("What is known" in ln for ln in report.case_table(full)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print("FAILED: %s" % "; ".join(failures))
        return 1
    print("all report checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
